"""caustic.distributed on a local Ray cluster (2 worker processes on this machine)."""

import os
import shutil

import numpy as np
import pytest

import caustic
from conftest import require_ray

ray = require_ray()
import caustic.distributed as cd  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    yield
    ray.shutdown()


def single_process(passes, integrator=None, **params):
    return caustic.render_passes(caustic.load_default(res=24), 0, passes, integrator=integrator, **params)


def test_distributed_render_matches_the_single_process_render():
    res = cd.render(None, passes=8, batch_passes=2, defaults={"res": 24})
    one = single_process(8)
    assert res.buffer.ranges == [(0, 8)] and res.passes == 8
    assert res.failures == [] and res.tasks_submitted == 4 and not res.interrupted
    np.testing.assert_allclose(res.buffer.data, one.data, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res.image, one.image(), rtol=1e-6, atol=1e-7)


def test_pppm_passes_distribute_too():
    params = {"photons_per_pass": 2000}
    res = cd.render(None, "pppm", passes=6, batch_passes=2, defaults={"res": 24}, params=params)
    one = single_process(6, "pppm", **params)
    np.testing.assert_allclose(res.buffer.data, one.data, rtol=1e-9, atol=1e-12)


def test_failed_batches_are_retried_and_every_pass_is_merged_exactly_once():
    # Batch 1 raises on its first attempt; batch 2's first attempt kills its worker process.
    res = cd.render(
        None, passes=10, batch_passes=2, defaults={"res": 24}, fail_first_attempt={1: "raise", 2: "exit"}
    )
    failed = sorted(i for i, attempt, _ in res.failures)
    assert failed == [1, 2], res.failures
    assert all(attempt == 0 for _, attempt, _ in res.failures)
    assert res.tasks_submitted == 5 + 2
    assert res.buffer.ranges == [(0, 10)] and res.passes == 10
    np.testing.assert_allclose(res.buffer.data, single_process(10).data, rtol=1e-9, atol=1e-12)


def test_a_batch_that_keeps_failing_fails_the_render():
    with pytest.raises(RuntimeError, match="failed 1 times"):
        cd.render(None, passes=4, batch_passes=2, defaults={"res": 16}, fail_first_attempt={0: "raise"},
                  max_attempts=1)


def test_time_budget_stops_and_keeps_only_complete_batches(tmp_path):
    out = tmp_path / "progressive.exr"
    res = cd.render(None, time=3.0, batch_passes=1, defaults={"res": 64}, output=[str(out)], output_every=0.5)
    assert res.interrupted and res.passes >= 1
    assert res.seconds < 3.0 + 5.0
    # The passes merged are whole batches, none twice (ranges are disjoint by construction).
    assert sum(b - a for a, b in res.buffer.ranges) == res.passes
    assert os.path.exists(out)
    np.testing.assert_array_equal(caustic.read(out), res.image)


def test_scene_files_travel_through_the_object_store(tmp_path):
    # A scene with an include and a mesh: the bundle holds the three files, and workers
    # render from the bundle alone.
    d = tmp_path / "scene"
    (d / "meshes").mkdir(parents=True)
    (d / "meshes" / "quad.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n")
    (d / "part.xml").write_text(
        '<scene version="3.0.0"><shape type="obj"><string name="filename" value="meshes/quad.obj"/>'
        '<bsdf type="diffuse"/></shape></scene>'
    )
    (d / "main.xml").write_text(
        '<scene version="3.0.0"><include filename="part.xml"/>'
        '<sensor type="perspective"><transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/>'
        '</transform><film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>'
        '</film></sensor><emitter type="point"><point name="position" value="0,0,2"/>'
        '<rgb name="intensity" value="5"/></emitter></scene>'
    )
    bundle, main = cd.bundle_scene(str(d / "main.xml"))
    assert sorted(bundle) == ["main.xml", "meshes/quad.obj", "part.xml"] and main == "main.xml"
    one = caustic.render_passes(caustic.load(d / "main.xml"), 0, 4)
    assert one.image().mean() > 0
    res = cd.render(str(d / "main.xml"), passes=4, batch_passes=2)
    np.testing.assert_allclose(res.buffer.data, one.data, rtol=1e-9, atol=1e-12)
    # Workers need only the bundle: with the originals deleted, a task still renders it.
    shutil.rmtree(d)
    task = ray.remote(max_retries=0)(cd._render_batch)
    digest = cd._bundle_digest(bundle, main, {})
    ref = task.remote(ray.put(bundle), main, {}, digest + "-fresh", None, {}, None, 0, 4, 1, None)
    again = caustic.PassBuffer.from_bytes(ray.get(ref))
    np.testing.assert_allclose(again.data, one.data, rtol=1e-9, atol=1e-12)


def test_cli_ray_flag_renders_through_the_driver(tmp_path, cli):
    # `caustic render --ray local` runs `python -m caustic.distributed` with this interpreter.
    import subprocess
    import sys

    out = tmp_path / "ray.exr"
    env = dict(os.environ, CAUSTIC_PYTHON=sys.executable)
    r = subprocess.run(
        # The CLI's built-in job uses the photon mapper; the default scene's own integrator is path.
        [cli, "render", "--ray", "local", "--integrator", "path", "--spp", "4", "--ray-batch", "2", "-D", "res=16",
         "--seed", "2", "-q", "-o", str(out)],
        env=env, capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    one = caustic.render_passes(caustic.load_default(res=16), 0, 4, seed=2)
    np.testing.assert_allclose(caustic.read(out), one.image(), rtol=1e-6, atol=1e-7)
    # Bad input in the driver is exit code 2, as for the CLI itself.
    r = subprocess.run([cli, "render", "--ray", "local", "--spp", "2", "--integrator", "sppm", "-q", "-o",
                        str(tmp_path / "x.exr")], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr
    assert "pppm" in r.stderr


def test_scene_problems_surface_on_the_driver_before_any_task(tmp_path):
    # A file read by an absolute path would not exist on a worker: refused up front.
    mesh = tmp_path / "abs.obj"
    mesh.write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nf 1 2 3\n")
    scene = tmp_path / "abs.xml"
    scene.write_text(
        f'<scene version="3.0.0"><shape type="obj"><string name="filename" value="{mesh}"/></shape>'
        '<emitter type="point"><point name="position" value="0,0,2"/></emitter></scene>'
    )
    with pytest.raises(ValueError, match="absolute path"):
        cd.render(str(scene), passes=2)
    # A scene the loader refuses is a SceneError on the driver, naming what is wrong. (This
    # used to be a constant emitter under vcm, which the bidirectional family now takes.)
    bad = tmp_path / "bad.xml"
    bad.write_text('<scene version="3.0.0"><shape type="sphere"/><emitter type="skylight"/></scene>')
    with pytest.raises(caustic.SceneError, match="skylight"):
        cd.render(str(bad), "vcm", passes=2)
