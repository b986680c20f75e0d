<scene version="0.6.0">
    <shape type="sphere">
        <bsdf type="dielectric">
            <float name="intIOR" value="1.5"/>
        </bsdf>
    </shape>
</scene>
