<scene version="3.0.0">
    <shape type="ply">
        <string name="filename" value="degenerate.ply"/>
        <emitter type="area">
            <rgb name="radiance" value="10"/>
        </emitter>
    </shape>
</scene>
