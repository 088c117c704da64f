"""The title page's fields (report/titlepage.py): the scene file's [report] table, the
command's --title-page over it, placeholders for the rest; bad fields are one error line."""
from __future__ import annotations

import pytest

from inprocess import run_main
from shadelab.errors import SceneError
from shadelab.report.strings import strings
from shadelab.report.titlepage import FIELDS, build, fields


def _file(tmp_path, text: str) -> str:
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_fields_come_from_the_file_then_the_command(tmp_path):
    path = _file(tmp_path, '[body]\na = 1.5\n\n[report]\nstudent = "Баскаков О. А."\ngroup = "08-306"\n'
                           'year = 2009\nteacher = "Измайлов А. А."\n')
    got = fields(path, [("teacher", "Другой Б. В."), ("city", "Москва")])
    assert got["student"] == "Баскаков О. А." and got["group"] == "08-306" and got["year"] == "2009"
    assert got["teacher"] == "Другой Б. В." and got["city"] == "Москва"  # the command wins
    assert got["university"] is None and set(got) == set(FIELDS)


def test_a_scene_with_a_report_table_loads_as_without_it(tmp_path):
    from shadelab import Scene

    plain = Scene.load(_file(tmp_path, "[body]\na = 1.5\n"))
    assert Scene.load(_file(tmp_path, '[body]\na = 1.5\n\n[report]\nstudent = "X"\n')) == plain


@pytest.mark.parametrize("lang", ["en", "ru"])
def test_missing_fields_are_placeholders(lang):
    t = strings(lang)
    page = build({k: None for k in FIELDS} | {"student": "Petrov P. P.", "year": "2026"}, t, "a cone")
    lines = [page.top, page.middle, (page.topic,), (page.variant,), tuple(r for row in page.signatures for r in row),
             (page.foot,)]
    parts = [part for group in lines for line in group for part in line]
    placeholders = {text for text, is_placeholder in parts if is_placeholder}
    assert t["title_placeholder_university"] in placeholders and t["title_placeholder_group"] in placeholders
    assert ("Petrov P. P.", False) in parts and ("2026", False) in parts
    assert all(text.startswith("[") and text.endswith("]") for text in placeholders)
    assert t["title_placeholder_student"] not in placeholders


@pytest.mark.parametrize("table, words", [
    ('[report]\nmark = "5"\n', '[report] "mark"'),
    ('[report]\nstudent = ["a"]\n', "must be text"),
    ('[report]\nstudent = ""\n', "1 to 200"),
    ('report = 3\n', "must be a table [report]"),
])
def test_a_bad_report_table_is_one_error_line(tmp_path, table, words):
    path = _file(tmp_path, table)
    result = run_main("report", path, "-o", str(tmp_path / "r.html"))
    assert result.status == 2 and len(result.lines) == 1, result.err
    assert result.lines[0].startswith("shadelab: error: ") and words in result.lines[0], result.lines
    with pytest.raises(SceneError):
        fields(path)
