<scene version="3.0.0">
    <shape type="rectangle">
        <transform name="to_world">
            <translate x="1" y="NaN" z="0"/>
        </transform>
    </shape>
</scene>
