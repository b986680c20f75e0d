<scene version="3.0.0">
    <bsdf type="diffuse">
        <texture type="bitmap" name="reflectance">
            <string name="filename" value="no_such_texture.png"/>
        </texture>
    </bsdf>
</scene>
