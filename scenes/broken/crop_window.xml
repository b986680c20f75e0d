<scene version="3.0.0">
    <sensor type="perspective">
        <film type="hdrfilm">
            <integer name="crop_width" value="16"/>
        </film>
    </sensor>
</scene>
