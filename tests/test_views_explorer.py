"""The explorer framework without a kernel: controls re-simulate, one run cache, the stored hint.

The same explorers in a real kernel, as papermill and nbval run them: tests/test_views_kernel.py.
"""
import matplotlib

matplotlib.use("Agg")

import base64  # noqa: E402

import nbformat  # noqa: E402
import pytest  # noqa: E402

import tetherlib as tl  # noqa: E402
import tetherlib.views as tv  # noqa: E402
from tetherlib.model.options import choices  # noqa: E402
from tetherlib.views import explorer as ex  # noqa: E402


def _png(box):
    (out,) = box.output.outputs
    return base64.b64decode(out["data"]["image/png"])


def test_controls_resimulate_and_redraw():
    box = tv.s0_n_explorer("arc_length", params=tl.MAST_6, S0=650.0, t_end=300.0)
    assert box.result().S0 == 650.0 and box.result().t_final == pytest.approx(300.0)
    first = _png(box)
    assert first[:8] == b"\x89PNG\r\n\x1a\n"
    box.controls["S0"].value = 640.0
    assert box.result().S0 == 640.0 and box.result().params.n_particles == 6
    assert _png(box) != first  # a new figure for the new run
    box.controls["N"].value = 11
    assert box.result().params.n_particles == 11
    assert box.status.value.startswith("the crawler had not reached an end body by the end time, t = 300.0 s")
    assert box.status.value.endswith("heading for the subsatellite); 0 joint crossings")


def test_full_explorer_reads_the_options_and_labels_alike():
    full = tv.full_explorer(params=tl.MAST_6, S0=650.0, t_end=200.0, plot="arc_length", animation_path=None)
    assert list(full.controls) == ["S0", "N", "crossing", "lumping", "gravity"]
    for name in ("crossing", "lumping", "gravity"):
        assert full.controls[name].options == choices(name)
    full.controls["gravity"].value = "linear"
    assert full.result().params.gravity == "linear"
    study = tv.study_explorer("tension", t_end=200.0)
    assert study.controls["S0"].description == full.controls["S0"].description == "S0 (m)"
    assert study.controls["S0"].step == 0.5 and study.controls["S0"].continuous_update is False


@pytest.mark.slow  # ~5 s (nbval of notebook 05 draws the explorer in make test)
def test_every_explorer_view_draws():
    for view in tv.VIEWS:
        box = tv.study_explorer(view, t_end=400.0)
        assert box.result() is not None and len(box.output.outputs) == 1, view
    for kind in tv.PLOTS:
        box = tv.s0_n_explorer(kind, params=tl.MAST_6, t_end=400.0)
        assert _png(box)[:4] == b"\x89PNG", kind


def test_one_run_cache_is_shared():
    settings = (tl.MAST_6, 610.0, 250.0, 10.0)
    a = tv.s0_n_explorer("arc_length", params=tl.MAST_6, S0=610.0, t_end=250.0)
    b = tv.full_explorer(params=tl.MAST_6, S0=610.0, t_end=250.0, plot="trajectories", animation_path=None)
    assert a.result() is b.result() is tv.RUNS.get(*settings)[0]
    small = ex.RunCache(size=2)
    for s0 in (600.0, 601.0, 602.0):
        small.get(tl.MAST_6, s0, 50.0, 10.0)
    assert len(small) == 2


def test_failures_and_invalid_settings_are_shown_whole_not_cut(monkeypatch):
    partial = tl.simulate(tl.MAST_6, 600.0, t_end=100.0)
    message = ("integration stopped at t = 3410.3 s (string 2): the crawler re-crossed its joint at once "
               "(trapped at a kink: crossings would pile up) -- a message longer than any figure title; "
               "the partial result is on this exception's .result")
    shown = message.split("; the partial")[0]  # the API's pointer means nothing in a web page

    def failing(params, S0, t_end, dt_out):
        raise tl.SimulationError(message, partial)

    monkeypatch.setattr(ex, "simulate", failing)
    box = tv.full_explorer(params=tl.MAST_6, S0=600.0, t_end=1234.5, plot="crossings", animation_path=None)
    assert tv.RUNS.get(tl.MAST_6, 600.0, 1234.5, 10.0) == (partial, message)  # kept, with its partial result
    assert box.result() is partial
    assert box.status.value == (f"<b>failed</b>: the run failed: {ex.html.escape(shown)} "
                                "(what was computed up to then is drawn)")  # whole
    assert len(box.output.outputs) == 1  # the partial result is drawn

    def invalid(**values):
        raise ValueError("crossing='paper' exists for the rigid tether only")

    bad = tv.Explorer(box.controls, invalid, tv.PLOTS["arc_length"])
    assert bad.result() is None and bad.output.outputs == ()
    assert "invalid setting" in bad.status.value and "rigid tether only" in bad.status.value


def test_bad_arguments_raise_before_any_run():
    with pytest.raises(ValueError, match="plot"):
        tv.s0_n_explorer("nonsense", params=tl.MAST_6, run=False)
    with pytest.raises(ValueError, match="S0"):
        tv.s0_n_explorer(params=tl.MAST_6, S0=900.0, run=False)
    with pytest.raises(ValueError, match="s0_range"):
        tv.s0_n_explorer(params=tl.MAST_6, s0_range=(500.0, 1200.0, 1.0), run=False)
    with pytest.raises(ValueError, match="view"):
        tv.study_explorer("nonsense", run=False)


def test_the_displayed_bundle_is_the_hint_not_the_repr():
    box = tv.s0_n_explorer("arc_length", params=tl.MAST_6, run=False)
    bundle = box._repr_mimebundle_()
    assert bundle["text/plain"] == tv.HINT and tv.HINT in bundle["text/html"]
    assert "VBox" not in str(bundle) and ex.WIDGET_MIME in bundle  # a live front end still gets the widget


def test_hint_only_replaces_widget_views_in_stored_outputs():
    nb = nbformat.v4.new_notebook()
    widget = nbformat.v4.new_output("display_data", data={ex.WIDGET_MIME: {"model_id": "x"}, "text/plain": "VBox(...)"})
    figure = nbformat.v4.new_output("display_data", data={"image/png": "iVBOR", "text/plain": "<Figure>"})
    nb.cells = [nbformat.v4.new_code_cell("box", outputs=[widget, figure])]
    nb.metadata["widgets"] = {"state": {}}
    assert tv.hint_only(nb) == 1
    assert nb.cells[0].outputs[0]["data"] == {"text/plain": tv.HINT, "text/html": f"<p><i>{tv.HINT}</i></p>"}
    assert nb.cells[0].outputs[1]["data"]["image/png"] == "iVBOR"
    assert "widgets" not in nb.metadata
    nbformat.validate(nb)


def test_status_names_the_joint_and_the_reason_and_counts_right():
    box = tv.full_explorer(params=tl.MAST.with_(n_particles=21), S0=600.0, animation_path=None)
    box.controls["crossing"].value = "plastic"
    r = box.result()
    first = r.captures[0]  # the plastic map leaves the crawler no speed past a fold: it is held there
    assert f"joint {first['joint']}" in box.status.value
    assert ex.html.escape(str(first["reason"])) in box.status.value
    assert box.status.value.endswith(f"; {r.n_crossings} joint crossings")
    one = tv.s0_n_explorer("arc_length", params=tl.MAST_6, S0=650.0, t_end=1500.0)
    assert one.result().n_crossings == 1 and one.status.value.endswith("; 1 joint crossing")


@pytest.mark.slow  # ~12 s: the app's animation rendered
def test_the_app_animation_is_offered_in_memory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    box = tv.full_explorer(params=tl.MAST_6, S0=650.0, t_end=300.0, download_animation=True, animation_path=None)
    button = next(b for b in box.children[0].children if getattr(b, "description", "") == "animation")
    button.click()
    shown = box.children[-1]
    link, image = shown.children
    assert image.value[:6] == b"GIF89a" and image.format == "gif"
    assert f'href="data:image/gif;base64,{ex.base64.b64encode(image.value).decode()}"' in link.value
    assert 'download="tether_N6_S0_650_elastic.gif"' in link.value
    assert list(tmp_path.iterdir()) == []  # nothing written where the server runs
    box.controls["S0"].value = 640.0
    assert shown.children == ()  # the animation of the old run is gone with it
