# 8x8 test texture: a colour ramp with a bright corner, as sRGB 8-bit PNG/BMP/TGA and linear HDR.
import mitsuba as mi, numpy as np, struct
mi.set_variant('scalar_rgb')
W = H = 8
img = np.zeros((H, W, 3), np.uint8)
for y in range(H):
    for x in range(W):
        img[y, x] = (int(255 * x / 7), int(255 * y / 7), 255 if (x + y) % 2 else 40)
img[0, 0] = (255, 255, 255)
b = mi.Bitmap(img, mi.Bitmap.PixelFormat.RGB); b.set_srgb_gamma(True)
b.write('ramp.png')
# BMP: 24-bit, bottom-up rows, BGR, rows padded to 4 bytes (8*3 = 24, no padding)
rows = b''.join(bytes(img[y, x, ::-1].tobytes()) for y in range(H - 1, -1, -1) for x in range(W))
hdr = struct.pack('<2sIHHI', b'BM', 54 + len(rows), 0, 0, 54) + struct.pack('<IiiHHIIiiII', 40, W, H, 1, 24, 0, len(rows), 2835, 2835, 0, 0)
open('ramp.bmp', 'wb').write(hdr + rows)
# TGA: uncompressed true colour, 24 bit, origin top-left (descriptor bit 5)
tga = struct.pack('<BBBHHBHHHHBB', 0, 0, 2, 0, 0, 0, 0, 0, W, H, 24, 0x20)
tga += b''.join(bytes(img[y, x, ::-1].tobytes()) for y in range(H) for x in range(W))
open('ramp.tga', 'wb').write(tga + bytes(8) + b'TRUEVISION-XFILE.\0')
# HDR: linear floats (values above 1 included)
lin = np.array(mi.Bitmap(img, mi.Bitmap.PixelFormat.RGB).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, False), copy=True) * 1.5
mi.Bitmap(lin.astype(np.float32)).write('ramp.hdr')
for f in ['ramp.png', 'ramp.bmp', 'ramp.tga', 'ramp.hdr']:
    m = np.array(mi.Bitmap(f).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, False))
    print(f, m[0, 0], m[3, 5], m.shape)
# bumps.png: 16x16 8-bit grey heights for the bumpmap reference (load with raw=true)
hb = np.zeros((16, 16, 1), np.uint8)
for y in range(16):
    for x in range(16):
        hb[y, x, 0] = int(round(255 * (0.5 + 0.35 * np.sin(2 * np.pi * x / 5) * np.cos(2 * np.pi * y / 4) + 0.15 * ((x * 7 + y * 3) % 5 == 0))))
mi.Bitmap(hb, mi.Bitmap.PixelFormat.Y).write('bumps.png')
print('bumps.png', np.array(mi.Bitmap('bumps.png'))[3, 5])
