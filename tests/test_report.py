"""``shadelab report``: every number in the report equals what ``info``, ``render
--frame-json``, ``probe``, ``plot`` and ``compare`` print for the same scene (the HTML's
tagged numbers and the PDF's text), the PDF's page size and GOST margins measured, the
HTML opened in headless Chromium with the network blocked, and byte identity of reruns."""
from __future__ import annotations

import base64
import json
import math
import re
import shutil
import subprocess
import tomllib
from html.parser import HTMLParser
from pathlib import Path

import pytest

from inprocess import assert_clean, run_main

# A small frame keeps the reports quick; every command below gets the same --set.
SCENE = ("--set", "render.width=200", "--set", "render.height=150")
MM = 72.0 / 25.4  # PDF points per millimetre
A4 = (210 * MM, 297 * MM)
MARGINS = {"left": 30 * MM, "right": 15 * MM, "top": 20 * MM, "bottom": 20 * MM}
MINUS = "\u2212"


# All but one test read the report this module's fixtures write (tens of seconds): slow.
pytestmark = pytest.mark.slow


def _report(tmp: Path, name: str, *extra: str) -> bytes:
    path = tmp / name
    result = run_main("report", *SCENE, *extra, "-o", str(path))
    assert_clean(result)
    assert result.status == 0, result.err
    return path.read_bytes()


def _json(*args: str):
    result = run_main(*args)
    assert result.status == 0, result.err
    return json.loads(result.out)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("report")


@pytest.fixture(scope="module")
def html_en(folder):
    return _report(folder, "report.html").decode("utf-8")


@pytest.fixture(scope="module")
def pdf_ru(folder):
    return _report(folder, "report.pdf", "--lang", "ru")


@pytest.fixture(scope="module")
def commands(folder):
    """What the other commands say about the same scene."""
    frame_json = folder / "frame.json"
    assert run_main("render", *SCENE, "-o", str(folder / "frame.png"), "--frame-json", str(frame_json)).status == 0
    scene = tomllib.loads(run_main("scene", *SCENE).out)
    return {
        "info": _json("info", *SCENE, "--json"),
        "frame": json.loads(frame_json.read_text()),
        "frame_bytes": frame_json.read_bytes(),
        "scene": scene,
        "lobe": _json("plot", "lobe", *SCENE, "--models", "all", "--json"),
        "albedo": _json("plot", "albedo", *SCENE, "--models", "all", "--json"),
        "compare": _json("compare", *SCENE, "--set", "material.model=phong", "--b", "material.model=blinn_phong",
                         "-o", str(folder / "cmp.png"), "--json"),
    }


# Where a number in the HTML's text need not be tagged: quoted inputs and commands (<pre>,
# <code>: the scene file, command lines, the record's summary), formulas (<math>: checked on
# their own below), the title page (the student's own fields), the page's <title> and styles.
_UNTAGGED_ELEMENTS = {"pre", "code", "math", "style", "title", "header"}
_VOID = {"meta", "img", "br", "hr", "input", "link", "col", "mspace", "mprescripts", "none"}


class _Spans(HTMLParser):
    """Every <span class="num" data-src data-value>text</span>, every img src / a href, the
    record links (download name -> (keys, data URI)), and the text outside tagged numbers
    and _UNTAGGED_ELEMENTS."""

    def __init__(self):
        super().__init__()
        self.nums, self.urls, self.images, self._open = [], [], {}, None
        self.links, self.text, self.maths, self._stack = {}, [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag not in _VOID:
            self._stack.append(tag)
        if tag == "span" and a.get("class") == "num":
            self._open = [a["data-src"], json.loads(a["data-value"]), ""]
        if tag == "img" and "data-name" in a:
            self.images[a["data-name"]] = a["src"]
        if tag == "a" and "download" in a and "data-keys" in a:
            self.links[a["download"]] = (json.loads(a["data-keys"]), a["href"])
        if tag == "math":
            self.maths.append([])
        for key in ("src", "href"):
            if key in a:
                self.urls.append(a[key])

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag not in _VOID:
            self._stack.pop()

    def handle_data(self, data):
        if self._open is not None:
            self._open[2] += data
        elif "mn" in self._stack:
            self.maths[-1].append(data)
        elif not _UNTAGGED_ELEMENTS & set(self._stack):
            self.text.append((self._stack[-1] if self._stack else "", data))

    def handle_endtag(self, tag):
        if tag == "span" and self._open is not None:
            self.nums.append(tuple(self._open))
            self._open = None
        if tag in self._stack:
            while self._stack.pop() != tag:
                pass


def _spans(html: str) -> _Spans:
    p = _Spans()
    p.feed(html)
    return p


def _shown(value, lang: str) -> str:
    """How the report must write a JSON value (written here independently of strings.py)."""
    if isinstance(value, str):  # a version
        return value
    if isinstance(value, bool):
        return {"en": {True: "yes", False: "no"}, "ru": {True: "да", False: "нет"}}[lang][value]
    if isinstance(value, list):
        return "[" + ("; " if lang == "ru" else ", ").join(_shown(v, lang) for v in value) + "]"
    text = str(value) if isinstance(value, int) else format(value, ".6g")
    text = text.replace("-", MINUS)
    return text.replace(".", ",") if lang == "ru" else text


def _path(data, path: str):
    """'S.phong[12]' -> data['S']['phong'][12]; 'mesh.positions#len' -> len(...)."""
    path, _, length = path.partition("#")
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", path):
        data = data[int(part[1:-1])] if part.startswith("[") else data[part]
    return len(data) if length == "len" else data


def _versions() -> dict:
    """The versions the report must show, asked of the installation itself."""
    import platform
    from importlib.metadata import version

    return {"shadelab": version("shadelab"), "python": platform.python_version(), "numpy": version("numpy"),
            "numba": version("numba")}


def _expected(src: str, commands: dict, probes: dict, frames: dict | None = None):
    head, _, rest = src.partition(".")
    if head == "scene":
        return commands["scene"][rest.split(".")[0]][rest.split(".")[1]]
    if head.startswith("probe["):
        return _path(probes[int(head[6:-1])], rest)
    if head == "versions":
        return _versions()[rest]
    if head == "frames":  # a picture's frame: what `render --set KEYS --frame-json` writes
        name, _, rest = rest.partition(".")
        return _path(frames[f"frame_{name}.json"]["record"], rest)
    return _path(commands[head], rest)


def _probe_records(nums) -> dict:
    """probe --json at each pixel the report probed (its pixel from the report itself)."""
    out = {}
    for src, value, _ in nums:
        m = re.fullmatch(r"probe\[(\d+)\]\.pixel", src)
        if m:
            x, y = value
            out[int(m.group(1))] = _json("probe", *SCENE, "--pixel", f"{x},{y}", "--json")
    return out


@pytest.fixture(scope="module")
def frames(html_en, folder):
    return cli_frames(html_en, folder, SCENE)


def cli_frames(html: str, folder: Path, scene: tuple) -> dict:
    """For each picture's attached record: `shadelab render SCENE --set KEYS -o P.png
    --frame-json P.json` with the keys the report lists for it, run here: the record's and
    image's bytes."""
    out = {}
    for name, (keys, uri) in _spans(html).links.items():
        sets = [w for k, v in keys.items() for w in ("--set", f"{k}={json.dumps(v)}")]
        png, record = folder / f"cli_{name}.png", folder / f"cli_{name}"
        result = run_main("render", *scene, *sets, "-o", str(png), "--frame-json", str(record))
        assert result.status == 0, result.err
        out[name] = {"keys": keys, "attached": base64.b64decode(uri.split(",", 1)[1]), "bytes": record.read_bytes(),
                     "record": json.loads(record.read_bytes()), "png": png.read_bytes()}
    return out


def test_every_number_in_the_html_is_the_commands(html_en, commands, frames):
    nums = _spans(html_en).nums
    probes = _probe_records(nums)
    assert len(probes) == 3  # the highlight, a grazing pixel, the cap
    for src, value, text in nums:
        expected = _expected(src, commands, probes, frames)
        assert value == expected, (src, value, expected)
        assert text == _shown(expected, "en"), (src, text)
    sources = {src for src, _, _ in nums}
    assert {f"info.{k}" for k in commands["info"]} <= sources
    assert {f"compare.{k}" for k, v in commands["compare"].items() if v is not None} <= sources
    for i, record in probes.items():
        assert {f"probe[{i}].{k}" for k in record if k not in ("formulas", "values", "vertices")} <= sources
    assert len(nums) > 150
    # the numbers in the prose and captions are tagged too
    assert {"scene.tessellation.tolerance", "lobe.theta_l", "frames.grid_lambert_flat.width",
            "frame.mesh.positions#len", "versions.shadelab"} <= sources


def _fixed_wording() -> list[str]:
    """Every fixed piece of the report's words (strings.py's tables, split at their
    {placeholders}): digits in these are wording ("4n − 4", "V − E + F = 2"), not data."""
    from shadelab.report import strings

    pieces = []
    for table in vars(strings).values():
        if isinstance(table, dict):
            for v in table.values():
                if isinstance(v, str):
                    pieces += re.split(r"\{\w+\}", v)
    return pieces


# Numbers that are the document's own structure: "Table 3." / "Figure 2." before a caption,
# and the probe table's column ordinals ("2: a grazing pixel", as numbered on the image).
_STRUCTURE = re.compile(r"^(Table|Figure|Таблица|Рисунок) \d+\. |^\d+: ")


def test_no_number_in_the_html_is_untagged(html_en, commands):
    """Outside the tagged spans, a digit appears only in the fixed wording, in the
    structure's numbers, in the curve names `plot lobe --json` gives, or in the places
    _UNTAGGED_ELEMENTS lists."""
    spans = _spans(html_en)
    wording = _fixed_wording() + list(commands["lobe"]["S"])
    untagged = []
    for tag, text in spans.text:
        text = _STRUCTURE.sub("", text.strip())
        if re.search(r"\d", text) and not any(text in piece for piece in wording):
            untagged.append((tag, text))
    assert untagged == []
    # and the check finds a number left in the prose
    spans.text.append(("p", "each frame 66 × 50 pixels"))
    assert any(re.search(r"\d", t) and not any(t in p for p in wording) for _, t in spans.text)


def test_the_formulas_numbers_are_constants_or_the_scenes(html_en, commands):
    """A formula with the scene's values put in shows the symbolic formula's constants and
    the frame's material values (as the report writes them), nothing else."""
    spans = _spans(html_en)
    material = commands["frame"]["material"]
    values = {_shown(v, "en") for v in material.values() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    constants = {n for m in spans.maths for n in m}
    # an equation's lines come in pairs (symbols, values); the constants of the symbolic lines
    # are their small integers and the kernels' floors
    assert constants, "no MathML numbers"
    odd = [n for n in constants if n not in values and not re.fullmatch(r"\d|10|0\.001|1e−?\d+|87|" + MINUS + r"?\d", n)]
    assert odd == [], odd
    shown = {n for m in spans.maths for n in m} & values
    assert {_shown(material["roughness"], "en"), _shown(material["f0"], "en")} <= shown


def test_the_default_pixels_are_what_they_claim(html_en, commands):
    nums = _spans(html_en).nums
    probes = _probe_records(nums)
    highlight, grazing, cap = (probes[i] for i in range(3))
    # The highlight's specular luminance is the largest of the three, the grazing pixel's N.V
    # the smallest, and the cap pixel's normal is the cutting plane's, turned into the world.
    luma = [0.2126, 0.7152, 0.0722]
    spec = [sum(c * w for c, w in zip(p["specular"], luma)) for p in (highlight, grazing, cap)]
    assert spec[0] >= max(spec)
    assert grazing["n_dot_v"] < 0.25 and grazing["n_dot_l"] > 0
    A, B, C, _ = commands["scene"]["body"]["plane"]
    plane = [A, B, C]
    norm = math.sqrt(sum(c * c for c in plane))
    model = [[r[i] for i in range(3)] for r in commands["frame"]["model"][:3]]
    # The kept part holds the base (the origin, where the plane's value is D): the
    # outward normal points away from it.
    sign = 1.0 if commands["scene"]["body"]["plane"][3] < 0 else -1.0
    world = [sum(model[r][c] * sign * plane[c] / norm for c in range(3)) for r in range(3)]
    length = math.sqrt(sum(w * w for w in world))
    assert sum(a * b / length for a, b in zip(world, cap["normal"])) == pytest.approx(1.0, abs=1e-4)


def test_the_html_attaches_the_frame_record_byte_for_byte(html_en, commands):
    urls = _spans(html_en).urls
    records = [u for u in urls if u.startswith("data:application/json;base64,")]
    scene = [u for u in records if base64.b64decode(u.split(",", 1)[1]) == commands["frame_bytes"]]
    assert len(scene) >= 1  # frame.json, and the probe marks' frame (the scene's)


# Pictures that are plots, not frames: they have no frame record (their data is `plot --json`).
_PLOTS = {"lobe", "albedo", "compare"}


def test_every_picture_has_its_frame_record(html_en, frames):
    """Each frame picture links its record, made by `render` with the keys listed; the
    comparison figure links both of its frames."""
    pictures = set(_spans(html_en).images) - _PLOTS
    assert {f"frame_{p}.json" for p in pictures} | {"frame_compare_a.json", "frame_compare_b.json"} == set(frames)
    for name, f in frames.items():
        assert f["attached"] == f["bytes"], name  # byte for byte what `render --frame-json` writes


def test_each_picture_is_what_its_keys_render(html_en, frames):
    """The embedded picture is the very image `render --set KEYS` draws (the probe marks:
    the scene's frame with rings drawn over, so only most pixels)."""
    images = _spans(html_en).images
    for name, f in frames.items():
        picture = name.removeprefix("frame_").removesuffix(".json")
        if picture not in images:
            continue
        ours, theirs = _png_array(base64.b64decode(images[picture].split(",", 1)[1])), _png_array(f["png"])
        same = (ours == theirs).all(axis=2).mean()
        assert same == 1.0 or (picture == "probe_marks" and same > 0.9), (picture, same)


@pytest.fixture(scope="module")
def gl():
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from gl_reference import GLReference

    try:
        return GLReference()
    except Exception as e:  # say what is missing rather than skip
        pytest.fail(f"no OpenGL through EGL here (Mesa's libEGL and llvmpipe are needed): {e}")


def _redrawn(gl, record: dict):
    """The frame drawn by OpenGL (tests/gl_reference.py) from its record alone."""
    from gl_reference import from_record

    frame, mesh, tone = from_record(record)
    gl.set_frame(frame, mesh, lighting=record["render"]["shading"], **tone)
    return gl.draw(record["render"]["background"])


def _agreement(ours, theirs, background) -> tuple[float, float]:
    """(PSNR in dB, share of pixels within 3 levels) over the pixels either image covers."""
    import numpy as np

    bg = np.round(np.asarray(background) * 255)
    covered = (np.abs(ours.astype(int) - bg) > 0).any(axis=2) | (np.abs(theirs.astype(int) - bg) > 0).any(axis=2)
    diff = ours[covered].astype(float) - theirs[covered].astype(float)
    mse = float((diff ** 2).mean())
    return (math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)), float((np.abs(diff).max(axis=1) <= 3).mean())


def test_each_shaded_record_redraws_its_picture_in_opengl(html_en, frames, gl):
    """Every record of a shaded colour frame, drawn by OpenGL from the record alone, gives
    the report's picture (the comparison's frames: `render`'s image of their keys)."""
    images = _spans(html_en).images
    drawn = 0
    for name, f in frames.items():
        record = f["record"]
        if record["render"]["mode"] != "shaded" or record["render"]["show"] != "colour":
            continue  # lines and term views: no OpenGL port; the test above holds them to `render`
        picture = name.removeprefix("frame_").removesuffix(".json")
        if picture == "probe_marks":
            continue  # rings drawn over: its record is the scene's, whose frame is drawn as mode_shaded
        ours = _png_array(base64.b64decode(images[picture].split(",", 1)[1])) if picture in images \
            else _png_array(f["png"])
        psnr, within3 = _agreement(ours, _redrawn(gl, json.loads(f["attached"])), record["render"]["background"])
        assert psnr >= 40.0 and within3 >= 0.998, (picture, psnr, within3)
        drawn += 1
    assert drawn >= 14  # the shaded mode, the 12 grid frames, the comparison's two
    # not a match any record would give: another model's record against this picture
    other = json.loads(frames["frame_grid_lambert_phong.json"]["attached"])
    ours = _png_array(base64.b64decode(images["grid_cook_torrance_phong"].split(",", 1)[1]))
    assert _agreement(ours, _redrawn(gl, other), other["render"]["background"])[1] < 0.9


def _png_array(data: bytes):
    import io

    import numpy as np
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


@pytest.mark.parametrize("term", ["D", "F", "G", "n_dot_l"])
def test_term_views_are_what_render_draws(html_en, folder, term):
    """The report draws its term views from the probe's buffers: they must be the very
    pixels of `shadelab render --set render.show=TERM --set render.legend=true`."""
    uri = _spans(html_en).images[f"term_{term}"]
    ours = _png_array(base64.b64decode(uri.split(",", 1)[1]))
    out = folder / f"term_{term}.png"
    assert run_main("render", *SCENE, "--set", f"render.show={term}", "--set", "render.legend=true",
                    "-o", str(out)).status == 0
    assert (ours == _png_array(out.read_bytes())).all()


def test_the_html_fetches_nothing(html_en):
    urls = _spans(html_en).urls
    assert urls and all(u.startswith("data:") for u in urls), [u[:40] for u in urls if not u.startswith("data:")]
    assert not re.search(r"(?i)(https?:)?//[a-z0-9.-]+\.[a-z]{2,}/", html_en.replace("http://www.w3.org/1998/Math"
                                                                                    "/MathML", ""))
    assert "<script" not in html_en and "<link" not in html_en
    # MathML for the formulas: H, R, and every model's colour and S at least (2 + 4 x 2)
    assert html_en.count("<math") >= 10 and "<mfrac>" in html_en


def _pdf_text(pdf: bytes) -> str:
    import io

    from pypdf import PdfReader

    return "".join(page.extract_text() for page in PdfReader(io.BytesIO(pdf)).pages)


def _squeezed(text: str) -> str:
    return re.sub(r"\s+", "", text)


def test_every_number_in_the_pdf_is_the_commands(pdf_ru, html_en, commands, frames):
    """The Russian PDF writes the numbers the HTML tags (the same sources), in Russian."""
    text = _squeezed(_pdf_text(pdf_ru))
    nums = _spans(html_en).nums
    probes = _probe_records(nums)
    missing = []
    for src, _, _ in nums:
        shown = _squeezed(_shown(_expected(src, commands, probes, frames), "ru"))
        if shown not in text:
            missing.append((src, shown))
    assert not missing, missing[:10]
    # and a value that is not there is found missing: the check can fail
    assert _squeezed(_shown(commands["info"]["max_deviation"] * 1.001, "ru")) not in text


def test_no_fraction_in_the_pdf_is_untagged(pdf_ru, html_en, commands, frames):
    """Every number the Russian PDF writes with a decimal comma (data, as the report writes
    it; code keeps the dot) is one the HTML tags, a formula's (the HTML's MathML), or the
    fixed wording's."""
    spans = _spans(html_en)
    probes = _probe_records(spans.nums)
    number = re.compile(r"\d+(?:,\d+)+(?:e[−-]?\d+)?")
    allowed = set()
    for src, _, _ in spans.nums:
        allowed |= set(number.findall(_shown(_expected(src, commands, probes, frames), "ru")))
    allowed |= {n.replace(".", ",") for m in spans.maths for n in m}
    allowed |= {n for piece in _fixed_wording() for n in number.findall(piece)}
    for code in re.findall(r"<pre><code>(.*?)</code></pre>", html_en, re.S):  # commands: --pixel X,Y
        allowed |= set(number.findall(code))
    found = set(number.findall(_pdf_text(pdf_ru)))
    assert len(found) > 50
    # a formula's exponent extracts glued to its base ("0,25²" as "0,252")
    assert sorted(n for n in found - allowed if n[:-1] not in allowed) == []


def test_the_pdf_is_russian(pdf_ru):
    text = _pdf_text(pdf_ru)
    # typst's hyphen (a break opportunity) extracts as U+00AD where a word was hyphenated
    # across lines and in some headings: compare without hyphens
    squeezed = _squeezed(text).replace("\xad", "").replace("-", "")
    for phrase in ("Модель Кука-Торренса", "Модель Фонга", "Модель Блинна-Фонга", "вектор полупути", "нормаль",
                   "Ламбертово отражение", "Задание", "Воспроизводимость"):
        assert _squeezed(phrase).replace("-", "") in squeezed, phrase
    from shadelab.report.strings import EN

    for key in ("goal", "theory_intro", "interp_text", "certificate_text"):  # no English prose left
        assert _squeezed(EN[key]).replace("-", "")[:30] not in squeezed, key


def test_the_pdf_opens_with_a_gost_title_page(pdf_ru):
    """Page 1: the organisation, the document, the topic, the signatures, the city and year,
    the fields not given shown as placeholders; page 2 is the contents, numbered 2."""
    import io

    from pypdf import PdfReader

    pages = PdfReader(io.BytesIO(pdf_ru)).pages
    first = _squeezed(pages[0].extract_text())
    for words in ("[министерство]", "[университет]", "Кафедра[кафедра]", "ОТЧЁТ", "олабораторнойработе№[номер]",
                  "покурсу«Компьютернаяграфика»", "ОСНОВЫПОСТРОЕНИЯФОТОРЕАЛИСТИЧНЫХИЗОБРАЖЕНИЙ",
                  "Вариант[вариант]:прямойусечённыйэллиптическийконус", "Выполнил:", "студентгруппы[группа]",
                  "[ФамилияИ.О.студента]", "Проверил:", "[ФамилияИ.О.преподавателя]", "[город]"):
        assert words in first, words
    assert "Содержание" not in first and "Содержание" in pages[1].extract_text()


def test_pdf_pages_are_a4_with_gost_margins(pdf_ru):
    import io

    import pdfplumber

    with pdfplumber.open(io.BytesIO(pdf_ru)) as pdf:
        assert len(pdf.pages) >= 5
        for number, page in enumerate(pdf.pages, 1):
            assert (float(page.width), float(page.height)) == pytest.approx(A4, abs=0.05)
            inner = (MARGINS["left"] - 0.5, MARGINS["top"] - 0.5, page.width - MARGINS["right"] + 0.5,
                     page.height - MARGINS["bottom"] + 0.5)
            footer = []
            for ch in page.chars:
                if ch["text"].isspace():  # a line's trailing space draws nothing
                    continue
                box = (ch["x0"], ch["top"], ch["x1"], ch["bottom"])
                if box[1] >= inner[3]:
                    footer.append(ch)
                    continue
                assert inner[0] <= box[0] and box[2] <= inner[2] and inner[1] <= box[1], (number, ch["text"], box)
            for im in page.images:
                box = (im["x0"], im["top"], im["x1"], im["bottom"])
                assert inner[0] <= box[0] and box[2] <= inner[2] and inner[1] <= box[1] and box[3] <= inner[3], \
                    (number, box)
            if number == 1:  # the title page: counted, not numbered (GOST 7.32-2017)
                assert footer == [], "".join(c["text"] for c in footer)
                continue
            # the only thing below the text area is the page number, centred in the text width
            assert "".join(c["text"] for c in footer) == str(number)
            middle = (min(c["x0"] for c in footer) + max(c["x1"] for c in footer)) / 2
            assert middle == pytest.approx((MARGINS["left"] + page.width - MARGINS["right"]) / 2, abs=1.0)
        assert sum(len(p.images) for p in pdf.pages) >= 20


def test_bad_output_is_one_error_line(tmp_path):
    for args, words in ((("-o", str(tmp_path / "r.docx")), ".docx"),
                        (("-o", str(tmp_path / "nowhere" / "r.pdf")), "no such folder"),
                        (("--probe", "9999,1", "-o", str(tmp_path / "r.pdf")), "--probe"),
                        (("--lang", "de", "-o", str(tmp_path / "r.pdf")), "--lang"),
                        (("--title-page", "colour=red", "-o", str(tmp_path / "r.pdf")), "allowed are ministry"),
                        (("--title-page", "student", "-o", str(tmp_path / "r.pdf")), "KEY=VALUE")):
        result = run_main("report", *SCENE, *args)
        assert result.status == 2 and len(result.lines) == 1, result.err
        assert result.lines[0].startswith("shadelab: error: ") and words in result.lines[0], result.err
    assert list(tmp_path.iterdir()) == []  # nothing written, no temporary left


@pytest.mark.slow
def test_reruns_are_byte_identical(folder, html_en, pdf_ru, monkeypatch):
    """The same command (the report shows it, -o included) gives the same bytes, computed
    again: the process's kept albedo curves, checked bodies and polyhedra are set aside."""
    from shadelab import scene
    from shadelab.analysis import albedo
    from shadelab.pipeline import renderer

    def fresh():
        for module, name in ((albedo, "_CURVES"), (scene, "_CHECKED_BODIES"), (renderer, "_MESHES")):
            monkeypatch.setattr(module, name, {})

    fresh()
    assert _report(folder, "report.html").decode("utf-8") == html_en
    fresh()
    assert _report(folder, "report.pdf", "--lang", "ru") == pdf_ru


@pytest.mark.slow
def test_given_probe_pixels_are_probed(folder):
    html = _report(folder, "given.html", "--probe", "100,75", "3,3").decode("utf-8")
    nums = _spans(html).nums
    pixels = [value for src, value, _ in nums if src.endswith(".pixel")]
    assert pixels == [[100, 75], [3, 3]]
    hits = [value for src, value, _ in nums if src.endswith(".hit")]
    assert hits == [True, False]  # the corner is off the body


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium package is not installed")
def test_html_opens_in_chromium_offline_with_every_image(folder, html_en):
    """The report, with a script added that counts loaded images (naturalWidth > 0) after
    the load event, opened with every host unresolvable and a dead proxy."""
    script = ("<script>addEventListener('load', () => { const i = [...document.images]; const p ="
              " document.createElement('pre'); p.id = 'loaded'; p.textContent = i.length + ' ' +"
              " i.filter(x => x.complete && x.naturalWidth > 0).length + ' ' + document.querySelectorAll('math')"
              ".length; document.body.append(p); });</script>")
    page = html_en.replace("style-src 'unsafe-inline'", "style-src 'unsafe-inline'; script-src 'unsafe-inline'")
    page = page.replace("</body>", script + "</body>")
    path = folder / "chromium.html"
    path.write_text(page, encoding="utf-8")
    result = subprocess.run(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                             "--proxy-server=127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND",
                             "--virtual-time-budget=10000", "--dump-dom", path.as_uri()],
                            capture_output=True, text=True, timeout=180)
    match = re.search(r'<pre id="loaded">(\d+) (\d+) (\d+)</pre>', result.stdout)
    assert match, result.stderr[-2000:]
    total, loaded, maths = map(int, match.groups())
    assert total == html_en.count("<img ") and total >= 20
    assert loaded == total
    assert maths == html_en.count("<math ")


def test_every_body_kind_and_language_is_covered():
    from shadelab.geometry.bodies import KINDS
    from shadelab.report.content import BODY_KEYS
    from shadelab.report.strings import EN, RU, strings

    assert set(BODY_KEYS) == set(KINDS)
    assert set(EN) == set(RU)
    for lang in ("en", "ru"):
        t = strings(lang)
        assert set(t.kinds) == set(KINDS) and set(t.kind_descriptions) == set(KINDS)
    cyrillic = re.compile("[а-яё]", re.I)
    formulas_only = {"check_deviation", "check_euler", "none", "compare_psnr", "compare_bar", "compare_diff_title",
                     "title_course_close"}
    assert [k for k, v in RU.items() if not cyrillic.search(v) and k not in formulas_only] == []


def test_the_russian_pdf_draws_russian_legends(pdf_ru):
    """The term views in the Russian PDF (its images, read back by pypdf) carry legends whose
    titles are the Russian words (drawn here as tests/test_report_language.py draws them),
    and no English title."""
    import io

    import numpy as np
    from pypdf import PdfReader

    from shadelab.pipeline import legend as lg
    from shadelab.pipeline.term_views import _SCALARS, Legend
    from test_report_language import _dejavu, _title_band

    from PIL import ImageFont

    width, height = (int(v.split("=")[1]) for v in SCENE[1::2])
    x0, y0, w, h = lg.legend_box(height, width)
    size = 11 if w >= 120 else 9

    def band(term, lang):
        lines = lg.title_lines(Legend(_SCALARS[term][0]), w, lang)
        font = _dejavu(size) if lang == "ru" else ImageFont.load_default(size)
        return _title_band(lines, w, size, font)

    pictures = [np.asarray(im.image.convert("RGB")) for page in PdfReader(io.BytesIO(pdf_ru)).pages
                for im in page.images]
    pictures = [p for p in pictures if p.shape[:2] == (height, width)]
    for term in ("D", "F", "G", "n_dot_l"):
        ru, en = band(term, "ru"), band(term, "en")
        crops = [p[y0:y0 + ru.shape[0], x0:x0 + w] for p in pictures]
        assert sum((c == ru).all() for c in crops) == 1, term
        assert not any(p[y0:y0 + en.shape[0], x0:x0 + w].shape == en.shape
                       and (p[y0:y0 + en.shape[0], x0:x0 + w] == en).all() for p in pictures), term


def test_the_pdf_attaches_every_pictures_record(pdf_ru, frames):
    """The PDF carries the same records as file attachments, byte for byte `render
    --frame-json`'s (the keys are the same in either language)."""
    import io

    from pypdf import PdfReader

    attached = PdfReader(io.BytesIO(pdf_ru)).attachments
    assert set(frames) | {"frame.json"} == set(attached)
    for name, f in frames.items():
        assert attached[name] == [f["bytes"]], name
