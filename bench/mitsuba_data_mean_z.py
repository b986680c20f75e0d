"""Image-mean z of caustic (or Mitsuba 3 scalar_rgb) against a mitsuba-data participating_media reference.

    bench/.venv/bin/python bench/mitsuba_data_mean_z.py CAUSTIC_BINARY STEM SEEDS WHO [SPP]

STEM e.g. homo_dielectric_envmap, SEEDS e.g. 0,1, WHO caustic, mitsuba or caustic,mitsuba, SPP
default 868 (Mitsuba's test budget at 48²). Each render's per-sample variance comes from the
`moment` integrator's channels the scenes ask for; the reference's variance of its mean is
its per-sample variance / 32000 (test_renders.py's default reference spp). Prints the image
mean (Y), the relative difference and z = Σ(x − ref) / sqrt(Σ var/spp + var_ref/32000) in X, Y, Z.
The scenes are read from /tmp/mdata/tests/scenes/participating_media (export mitsuba-data's
tests/ and common/ there; the meshes/ folder of participating_media too).
"""
import sys, os, subprocess, time
import numpy as np
import mitsuba as mi
mi.set_variant('scalar_rgb')
import drjit as dr
dr.set_thread_count(2)
d='/tmp/mdata/tests/scenes/participating_media'
caustic=sys.argv[1]; stem=sys.argv[2]; seeds=[int(s) for s in sys.argv[3].split(',')]; who=sys.argv[4].split(',')
spp=int(sys.argv[5]) if len(sys.argv)>5 else 868
REF_SPP=32000
def xyz(b): return np.array(b.convert(mi.Bitmap.PixelFormat.XYZ, mi.Struct.Type.Float32, False), copy=True).astype(np.float64)
ref=xyz(mi.Bitmap(f'{d}/refs/test_{stem}_ref_rgb.exr'))[...,:3]; rv=xyz(mi.Bitmap(f'{d}/refs/test_{stem}_ref_rgb_var.exr'))[...,:3]
N=ref.shape[0]*ref.shape[1]
def report(tag, img, m2, n):
    var=np.maximum(m2-img*img,0)
    d_=(img-ref).mean((0,1)); v=(var/n+rv/REF_SPP).sum((0,1))/N**2
    print(f'{stem} {tag}: mean Y {img[...,1].mean():.5f} ref {ref[...,1].mean():.5f} ({100*(img[...,1].mean()/ref[...,1].mean()-1):+.3f}%), image-mean z XYZ {d_/np.sqrt(v)}, rel sd of Y mean {np.sqrt(v[1])/ref[...,1].mean()*100:.3f}%, ref own rel sd {np.sqrt(rv[...,1].sum()/REF_SPP)/N/ref[...,1].mean()*100:.3f}%', flush=True)
    return d_, v
xml=f'{d}/test_{stem}_volpath.xml'
for s in seeds:
    if 'mitsuba' in who:
        scene=mi.load_file(xml, spp=spp, res=48)
        t=time.time(); scene.integrator().render(scene, seed=s, spp=spp, develop=True); dt=time.time()-t
        parts=dict(scene.sensors()[0].film().bitmap(raw=False).split())
        keys=list(parts)
        img=np.array(parts[keys[1]],copy=True).astype(np.float64); m2=np.array(parts[keys[2]],copy=True).astype(np.float64)
        report(f'mitsuba seed {s} ({dt:.0f}s)', img, m2, spp)
    if 'caustic' in who:
        out=f'/tmp/m16/{stem}_{s}.exr'
        subprocess.run([caustic,'render',os.path.basename(xml),'-D',f'spp={spp}','--spp',str(spp),'--seed',str(s),'-q','--threads','2','-o',out],cwd=d,check=True,capture_output=True)
        parts=dict(mi.Bitmap(out).split())
        img=np.array(parts['_arg_0'],copy=True).astype(np.float64); m2=np.array(parts['m2__arg_0'],copy=True).astype(np.float64)
        report(f'caustic seed {s}', img, m2, spp)
