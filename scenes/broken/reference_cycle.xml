<scene version="3.0.0">
    <bsdf type="twosided" id="outer">
        <ref id="inner"/>
    </bsdf>
    <bsdf type="mask" id="inner">
        <ref id="outer"/>
    </bsdf>
</scene>
