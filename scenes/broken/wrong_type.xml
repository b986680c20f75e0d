<scene version="3.0.0">
    <shape type="sphere">
        <rgb name="radius" value="1, 2, 3"/>
    </shape>
</scene>
