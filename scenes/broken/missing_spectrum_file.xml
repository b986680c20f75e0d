<scene version="3.0.0">
    <shape type="sphere">
        <bsdf type="diffuse">
            <spectrum name="reflectance" filename="data.spd"/>
        </bsdf>
    </shape>
</scene>
