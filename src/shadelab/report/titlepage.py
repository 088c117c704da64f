"""The report's title page, laid out as GOST 7.32-2017 lays out a title page: the ministry,
the organisation and its department at the top; the kind of document, the course, the
lab's topic and the variant in the middle; who did the work and who checked it (their
signatures' lines) below; the city and the year at the foot. The title page is page 1,
counted but not numbered.

The student's own details (name, group, teacher, university, ...) come from the scene
file's ``[report]`` table and ``shadelab report --title-page KEY=VALUE`` (which wins); a
field given by neither is shown as a placeholder in square brackets, to be filled in."""
from __future__ import annotations

import datetime
import os
import re
import tomllib
from dataclasses import dataclass

from ..errors import SceneError, quote

__all__ = ["FIELDS", "TitlePage", "fields", "parse_assignment", "build"]

# The fields, in the order the title page shows them.
FIELDS = ("ministry", "university", "department", "course", "lab", "variant", "student", "group",
          "teacher", "city", "year")
_MAX = 200  # characters in a field: one line of a title page
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


@dataclass(frozen=True)
class TitlePage:
    """The title page's lines, each (text, is_placeholder) parts joined; ``top``: the
    ministry, organisation and department; ``middle``: the document's kind and topic;
    ``signatures``: (role, name) rows; ``foot``: the city and year."""

    top: tuple
    middle: tuple
    topic: tuple
    variant: tuple
    signatures: tuple
    foot: tuple


def _checked(key: str, value, where: str) -> str:
    if key not in FIELDS:
        raise SceneError(f"{where} {quote(key)}: unknown title-page field; allowed are {', '.join(FIELDS)}")
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise SceneError(f"{where} {key} = {quote(str(value))}: must be text (a string)")
    text = str(value).strip()
    if not text or len(text) > _MAX or _CONTROL.search(text):
        raise SceneError(f"{where} {key} = {quote(text[:60])}: must be one line of 1 to {_MAX} characters")
    return text


def parse_assignment(text: str) -> tuple[str, str]:
    """``KEY=VALUE`` of --title-page, checked."""
    key, eq, value = text.partition("=")
    if not eq:
        raise SceneError(f"--title-page {quote(text)}: must be KEY=VALUE with KEY one of {', '.join(FIELDS)}")
    return key.strip(), _checked(key.strip(), value, "--title-page")


def _file_table(scene_path: str | None) -> dict:
    if not scene_path:
        return {}
    try:
        with open(scene_path, "rb") as f:
            table = tomllib.load(f).get("report", {})
    except (OSError, tomllib.TOMLDecodeError) as e:  # read once already by Scene.load: a race
        raise SceneError(f"scene {quote(os.fsdecode(scene_path))}: cannot be read again ({e})") from None
    if not isinstance(table, dict):
        raise SceneError("report: must be a table [report] of title-page fields")
    return {key: _checked(key, value, "[report]") for key, value in table.items()}


def fields(scene_path: str | None, overrides=()) -> dict:
    """key -> text, or None where neither the file's [report] nor ``overrides`` gives it
    (the year: the current year's, the clock's only part in a report)."""
    given = _file_table(scene_path)
    for key, value in overrides:
        given[key] = _checked(key, value, "--title-page")
    out = {key: given.get(key) for key in FIELDS}
    if out["year"] is None:
        out["year"] = str(datetime.datetime.now(datetime.timezone.utc).year)
    return out


def build(values: dict, t, body_name: str) -> TitlePage:
    """The title page in the language of ``t`` (report/strings.py's title_* words)."""

    def f(key):  # the field, or its placeholder
        v = values.get(key)
        return (v, False) if v is not None else (t["title_placeholder_" + key], True)

    def line(*parts):
        return tuple((p, False) if isinstance(p, str) else p for p in parts)

    course = values.get("course")
    course = (course, False) if course is not None else (t["title_course_default"], False)
    return TitlePage(
        top=(line(f("ministry")), line(f("university")), line(t["title_department"] + " ", f("department"))),
        middle=(line(t["title_kind"]), line(t["title_lab"] + " ", f("lab")),
                line(t["title_course"], course, t["title_course_close"])),
        topic=line(t["title_topic"]),
        variant=line(t["title_variant"] + " ", f("variant"), ": " + body_name),
        signatures=((line(t["title_done"]), line(t["title_student"] + " ", f("group")), line(f("student"))),
                    (line(t["title_checked"]), line(), line(f("teacher")))),
        foot=line(f("city"), " ", f("year")),
    )
