"""The Python API: load/render/write round trip, equality with the CLI, errors, the GIL,
interrupts, progress, passes."""

import os
import pickle
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import caustic


def small(res=24, **kw):
    return caustic.load_default(res=res, **kw)


def test_render_returns_float32_hwc_and_round_trips_through_files(tmp_path):
    scene = small(res=20)
    assert (scene.width, scene.height) == (20, 20)
    img = caustic.render(scene, spp=4)
    assert img.shape == (20, 20, 3) and img.dtype == np.float32
    assert img.flags["C_CONTIGUOUS"]
    assert np.isfinite(img).all() and img.mean() > 0.05
    for ext in ("exr", "pfm"):
        p = tmp_path / f"x.{ext}"
        caustic.write(p, img)
        back = caustic.read(p)
        assert back.shape == img.shape
        np.testing.assert_array_equal(back, img)
    caustic.write(tmp_path / "x.png", img, exposure=1.0)
    png = caustic.read(tmp_path / "x.png")
    assert png.shape == img.shape and png.max() <= 1.0
    # float64 input is accepted (converted); a wrong shape is refused.
    caustic.write(tmp_path / "y.exr", img.astype(np.float64))
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        caustic.write(tmp_path / "z.exr", img[:, :, :2])
    with pytest.raises(OSError, match="unsupported"):
        caustic.write(tmp_path / "z.bmp", img)


@pytest.mark.parametrize("integrator,extra", [("path", []), ("pppm", ["--passes", "3"]), ("bdpt", [])])
def test_array_equals_the_cli_exr_for_the_same_seed(tmp_path, cli, integrator, extra):
    out = tmp_path / "cli.exr"
    spp = [] if integrator == "pppm" else ["--spp", "3"]
    subprocess.run(
        [cli, "render", "-D", "res=24", "--integrator", integrator, *spp, *extra, "--seed", "5", "-q", "-o", str(out)],
        check=True,
        cwd=tmp_path,
        capture_output=True,
    )
    cli_img = caustic.read(out)
    img = caustic.render(small(), integrator=integrator, spp=3, seed=5)
    np.testing.assert_array_equal(img, cli_img)
    # And a different seed gives a different image (the comparison can fail).
    other = caustic.render(small(), integrator=integrator, spp=3, seed=6)
    assert np.abs(other - cli_img).max() > 1e-3


def test_scene_errors_raise_with_the_line_number(tmp_path):
    bad = '<scene version="3.0.0">\n  <shape type="sphere">\n    <float name="radius" value="x"/>\n  </shape>\n</scene>\n'
    with pytest.raises(caustic.SceneError, match=r"<string>:3:"):
        caustic.load_string(bad)
    f = tmp_path / "bad.xml"
    f.write_text(bad)
    with pytest.raises(caustic.SceneError, match=r"bad\.xml:3:") as e:
        caustic.load(f)
    assert isinstance(e.value, ValueError)
    with pytest.raises(caustic.SceneError, match="cannot read scene file"):
        caustic.load(tmp_path / "missing.xml")
    # Integrator keyword parameters are checked like XML parameters, by the same parser (no
    # XML is written from them), and the error names the keyword.
    with pytest.raises(caustic.SceneError, match="keyword 'bogus': unknown parameter 'bogus'"):
        caustic.render(small(), integrator="sppm", spp=1, bogus=1)
    with pytest.raises(caustic.SceneError, match=r"keyword 'alpha': .*alpha.* \(0, 1\)"):
        caustic.render(small(), integrator="sppm", spp=1, alpha=2.0)
    with pytest.raises(caustic.SceneError, match="keyword 'photons_per_pass'.*an integer"):
        caustic.render(small(), integrator="sppm", spp=1, photons_per_pass="many")
    with pytest.raises(caustic.SceneError, match="unknown integrator type 'nope'"):
        caustic.render(small(), integrator="nope")
    with pytest.raises(TypeError, match="expected bool, int, float or str"):
        caustic.render(small(), integrator="sppm", spp=1, alpha=[1])
    with pytest.raises(ValueError, match="spp"):
        caustic.render(small(), spp=0)


def test_defaults_as_keywords_and_warnings():
    s = caustic.load_default(res=16, spp=7)
    assert (s.width, s.spp) == (16, 7)
    with pytest.warns(caustic.CausticWarning, match="not used"):
        caustic.load_default(res=16, no_such_default=1)


def test_integrator_parameters_change_the_render():
    s = small()
    a = caustic.render(s, integrator="path", spp=2, max_depth=1)
    b = caustic.render(s, integrator="path", spp=2)
    # max_depth=1 drops the indirect light: the image is much darker.
    assert a.mean() < 0.8 * b.mean()
    # Every name of INTEGRATORS is accepted with parameters; bpm-style names fix the mode.
    img = caustic.render(s, integrator="vcm:ppm", spp=1, radius_factor=0.01)
    assert np.isfinite(img).all() and img.mean() > 0
    with pytest.raises(caustic.SceneError, match="unknown parameter 'mode'"):
        caustic.render(s, integrator="bpm", spp=1, mode="vcm")
    # The scene's own integrator is untouched by a render with another one.
    assert s.integrator == "path"
    np.testing.assert_array_equal(caustic.render(s, spp=2), b)


def test_render_releases_the_gil():
    scene = small(res=64)
    count = [0]
    running = threading.Event()
    done = threading.Event()

    def spin():
        running.set()
        while not done.is_set():
            count[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    running.wait()
    before = count[0]
    # One render thread leaves the other core to the spinning Python thread.
    _, info = caustic.render(scene, spp=160, threads=1, return_info=True)
    during = count[0] - before
    done.set()
    t.join()
    assert info["seconds"] > 0.2, info
    # A render holding the GIL would leave the spinning thread a handful of iterations at
    # most (it would run only at the 50 ms wake-ups); released, it runs all along.
    assert during > 100_000, f"only {during} iterations of a Python thread ran during the render"


def test_ctrl_c_interrupts_and_returns_the_partial_image():
    scene = small(res=64)
    timer = threading.Timer(0.7, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    with pytest.warns(caustic.CausticWarning, match="interrupted"):
        img, info = caustic.render(scene, time=60, threads=2, return_info=True)
    took = time.monotonic() - t0
    timer.join()
    assert took < 10, f"the render went on for {took:.1f}s after Ctrl-C"
    assert info["interrupted"] and info["keyboard_interrupt"]
    assert info["spp"] >= 1 and np.isfinite(img).all() and img.mean() > 0.05


def test_progress_callback_reports_and_can_stop():
    seen = []

    def cb(done, total, secs):
        seen.append((done, total, secs))

    caustic.render(small(), integrator="pppm", spp=4, photons_per_pass=500, progress=cb)
    assert [d for d, _, _ in seen] == sorted(d for d, _, _ in seen)
    assert seen[-1][0] == 4 and seen[-1][1] == 4
    # Returning False stops the render.
    _, info = caustic.render(
        small(res=64), time=60, progress=lambda d, t, s: d < 2, return_info=True, integrator="pppm",
        photons_per_pass=500,
    )
    assert info["interrupted"] and not info["keyboard_interrupt"] and info["spp"] < 50
    # A callback that raises stops the render and the error reaches the caller.
    with pytest.raises(ZeroDivisionError):
        caustic.render(small(res=64), time=60, progress=lambda d, t, s: 1 / 0)


def test_pass_buffers_merge_pickle_and_refuse_overlaps():
    s = small()
    whole = caustic.render_passes(s, 0, 6)
    a, b = caustic.render_passes(s, 0, 2), caustic.render_passes(s, 2, 4)
    m = caustic.merge([b, a])
    assert m.ranges == [(0, 6)] and m.passes == 6
    np.testing.assert_allclose(m.image(), whole.image(), rtol=1e-9, atol=1e-12)
    assert m.data.shape == (s.height, s.width, 4) and m.data.dtype == np.float64
    assert pickle.loads(pickle.dumps(m)) == m
    with pytest.raises(ValueError, match="overlap"):
        m.merge(a)
    with pytest.raises(caustic.SceneError, match="pppm"):
        caustic.render_passes(s, 0, 1, integrator="sppm")
    # One pass-buffer call with the full range equals the ordinary render of the same spp.
    np.testing.assert_array_equal(whole.image(), caustic.render(s, spp=6))


def test_pass_buffers_carry_moment_channels_and_write_them(tmp_path):
    xml = """<scene version="3.0.0">
      <integrator type="moment"><integrator type="path"/></integrator>
      <sensor type="perspective"><transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film></sensor>
      <shape type="sphere"><bsdf type="diffuse"/></shape><emitter type="constant"/></scene>"""
    s = caustic.load_string(xml)
    whole = caustic.render_passes(s, 0, 4)
    m = caustic.merge([caustic.render_passes(s, 2, 2), caustic.render_passes(s, 0, 2)])
    ch, cm = whole.channels(), m.channels()
    assert sorted(ch) == sorted(cm) and any(k.startswith("m2_") for k in ch)
    for k in ch:
        assert ch[k].shape == (6, 8)
        np.testing.assert_allclose(cm[k], ch[k], rtol=1e-6, atol=1e-9)
    out = tmp_path / "m.exr"
    m.write(out)
    assert out.stat().st_size > 0
    # A buffer without channels has none.
    assert caustic.render_passes(small(), 0, 1).channels() == {}


def _batch(args):
    first, count, integrator, params = args
    import caustic as c

    s = c.load_default(res=24)
    return c.render_passes(s, first, count, integrator=integrator, threads=1, **params).to_bytes()


@pytest.mark.parametrize(
    "integrator,params",
    [("path", {}), ("pppm", {"photons_per_pass": 2000}), ("vcm", {})],
)
def test_passes_rendered_in_separate_processes_merge_to_one_process(integrator, params):
    import concurrent.futures
    import multiprocessing

    batches = [(0, 3, integrator, params), (3, 2, integrator, params), (5, 3, integrator, params)]
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as ex:
        bufs = [caustic.PassBuffer.from_bytes(b) for b in ex.map(_batch, batches)]
    merged = caustic.merge(bufs)
    one = caustic.render_passes(caustic.load_default(res=24), 0, 8, integrator=integrator, **params)
    assert merged.ranges == one.ranges == [(0, 8)]
    # Stated tolerance: f64 summation order only (relative 1e-9 bounds it with room).
    np.testing.assert_allclose(merged.data, one.data, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(merged.image(), one.image(), rtol=1e-6, atol=1e-7)
    # The check can fail: one batch missing is far outside that tolerance.
    partial = caustic.merge(bufs[:2])
    assert np.abs(partial.image() - one.image()).max() > 1e-3


def test_concurrent_renders_of_one_scene_both_finish():
    # A scene is the world only; each render builds its own job, so two renders of one scene
    # run side by side (neither holds the GIL while it renders) and give their own images.
    scene = small(res=48)
    out = {}

    def job(name, integrator):
        out[name] = caustic.render(scene, integrator=integrator, spp=8, threads=1)

    threads = [threading.Thread(target=job, args=(n, i), daemon=True) for n, i in (("a", "path"), ("b", "bdpt"))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert not any(t.is_alive() for t in threads), "concurrent renders of one scene deadlocked"
    np.testing.assert_array_equal(out["a"], caustic.render(scene, integrator="path", spp=8))
    np.testing.assert_array_equal(out["b"], caustic.render(scene, integrator="bdpt", spp=8))


def test_render_from_its_own_progress_callback_works():
    # The scene is not locked by a render: a progress callback may render it again.
    scene = small()
    inner = []

    def cb(done, total, secs):
        if not inner:
            inner.append(caustic.render(scene, integrator="path", spp=1))

    outer = caustic.render(scene, integrator="pppm", spp=3, photons_per_pass=500, progress=cb)
    assert inner and inner[0].shape == outer.shape
    np.testing.assert_array_equal(inner[0], caustic.render(scene, integrator="path", spp=1))
    with pytest.raises(ValueError, match="seed"):
        caustic.render(scene, spp=1, seed=-1)
