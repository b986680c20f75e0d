<scene version="3.0.0">
    <sensor type="perspective">
        <film type="hdrfilm">
            <integer name="width" value="32"/>
            <integer name="height" value="32"/>
            <integer name="crop_offset_x" value="20"/>
            <integer name="crop_width" value="16"/>
        </film>
    </sensor>
</scene>
