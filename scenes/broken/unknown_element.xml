<scene version="3.0.0">
    <shape type="sphere">
        <color name="reflectance" value="0.5"/>
    </shape>
</scene>
