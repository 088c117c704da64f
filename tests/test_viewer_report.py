"""File -> Report...: the report of the scene on screen, written on a thread; Cancel
stops it and leaves nothing behind."""
import pytest

from shadelab import Scene

from viewer_support import isolate, shown_window

SMALL = {"render.width": 160, "render.height": 120, "tessellation.segments": 24}


@pytest.fixture(autouse=True)
def private_settings_and_no_modal_dialogs(tmp_path, monkeypatch):
    isolate(tmp_path, monkeypatch)


def test_file_menu_has_report_before_quit(qtbot):
    with shown_window(qtbot, Scene.default().updated(SMALL)) as w:
        texts = [a.text() for a in w.menuBar().actions()[0].menu().actions()]
        assert "&Report..." in texts
        assert texts.index("&Report...") < texts.index("&Quit")


def test_report_is_written_with_the_scene_on_screen(qtbot, tmp_path):
    from shadelab.viewer.report_action import start_report

    with shown_window(qtbot, Scene.default().updated(SMALL)) as w:
        w.apply({"material.model": "phong"})
        steps = []
        job = start_report(w, str(tmp_path / "r.html"), "ru")
        job.progressed.connect(lambda done, total: steps.append((done, total)))
        with qtbot.waitSignal(job.finished, timeout=300_000) as blocker:
            pass
        assert blocker.args == [None]
        html = (tmp_path / "r.html").read_text(encoding="utf-8")
        assert 'lang="ru"' in html and "Модель Фонга (модель сцены)" in html
        assert steps and steps[-1][0] == steps[-1][1]


def test_cancel_writes_nothing(qtbot, tmp_path):
    from shadelab.viewer.report_action import start_report

    with shown_window(qtbot, Scene.default().updated(SMALL)) as w:
        job = start_report(w, str(tmp_path / "r.pdf"), "en")
        job.cancel.set()  # as the dialog's Cancel does
        with qtbot.waitSignal(job.finished, timeout=300_000) as blocker:
            pass
        assert blocker.args == ["cancelled"]
        assert not any(p.name.startswith("r.pdf") or ".r.pdf" in p.name for p in tmp_path.iterdir())
