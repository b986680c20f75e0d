<scene version="3.0.0">
    <shape type="ply">
        <string name="filename" value="nan_vertex.ply"/>
    </shape>
</scene>
