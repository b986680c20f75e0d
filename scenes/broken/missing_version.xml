<scene>
    <shape type="sphere"/>
</scene>
