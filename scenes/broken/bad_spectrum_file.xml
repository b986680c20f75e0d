<scene version="3.0.0">
    <shape type="sphere">
        <bsdf type="conductor">
            <spectrum name="eta" filename="bad_spectrum.spd"/>
        </bsdf>
    </shape>
</scene>
