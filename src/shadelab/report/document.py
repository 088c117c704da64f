"""The report as a list of blocks (headings, paragraphs, tables, figures, formulas, code),
built once from the gathered Content in one language; html.py and pdf.py only lay the
blocks out. Every number is a ``Num`` that remembers where it came from (``src``: the
command's JSON and key) and its exact value, so the HTML can carry both and a test can
check them against the commands."""
from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

from . import formulas as fm
from .content import INTERPOLATIONS, MODEL_NAMES, MODES, TERMS, ALBEDO_ANGLES, Content
from .strings import Strings
from .user_model import STRINGS as USER_STRINGS

__all__ = ["Num", "Link", "Heading", "Para", "Table", "Figure", "Math", "Code", "Attachment", "Title", "build",
           "plain"]

# A text (a paragraph, a caption, a table cell) is a str, or a tuple of str and Num parts
# where numbers stand in the words ("each frame 66 × 50 pixels"): every number the report
# prints is a Num, and `plain` writes a text out.


@dataclass(frozen=True)
class Num:
    text: str  # as shown
    src: str  # e.g. "info.max_deviation", "probe[1].normal", "compare.psnr"
    value: object  # the JSON value


@dataclass(frozen=True)
class Link:
    """A table cell naming an attached file (the HTML links to it); ``keys``: the scene keys
    the file's frame changed (the HTML carries them for a reader, as data-keys)."""

    name: str
    keys: dict = field(default_factory=dict, hash=False, compare=False)


@dataclass(frozen=True)
class Title:
    """The title page (titlepage.TitlePage) and the fields it shows."""

    page: object
    fields: dict


def plain(text) -> str:
    """A text as its shown characters."""
    if isinstance(text, tuple):
        return "".join(plain(p) for p in text)
    if isinstance(text, Num):
        return text.text
    if isinstance(text, Link):
        return text.name
    return str(text)


def _fill(template: str, **values) -> tuple:
    """``template`` with each {name} replaced by values[name] (a Num or a str), as parts."""
    parts = []
    for i, piece in enumerate(re.split(r"\{(\w+)\}", template)):
        if i % 2:
            parts.append(values[piece])
        elif piece:
            parts.append(piece)
    return tuple(parts)


@dataclass(frozen=True)
class Heading:
    level: int
    text: str
    anchor: str = ""


@dataclass(frozen=True)
class Para:
    text: object  # a text (str, or str and Num parts); `code` in backquotes


@dataclass(frozen=True)
class Table:
    caption: object  # a text
    header: list
    rows: list  # of lists of str | Num
    widths: tuple = ()  # relative column widths (PDF)


@dataclass(frozen=True)
class Figure:
    caption: object  # a text
    images: list  # [(image name, label)]
    columns: int = 1
    row_labels: list = field(default_factory=list)  # a grid: one label per row
    column_labels: list = field(default_factory=list)
    width: float = 1.0  # of the text width (PDF)


@dataclass(frozen=True)
class Math:
    title: str
    equations: list  # [(latex, typst, note)]


@dataclass(frozen=True)
class Code:
    text: str


@dataclass(frozen=True)
class Attachment:
    name: str
    data: bytes
    label: str
    quiet: bool = False  # attached only: a table lists it (as a Link)


def numbers(blocks: list) -> dict[int, int]:
    """id(block) -> its number: tables and figures each counted from 1, in order."""
    out, count = {}, {Table: 0, Figure: 0}
    for b in blocks:
        if type(b) in count:
            count[type(b)] += 1
            out[id(b)] = count[type(b)]
    return out


def build(c: Content, t: Strings) -> list:
    blocks: list = [_title_page(c, t), Heading(0, t["title"]),
                    Para(_fill(t["subtitle"], version=_version(c, "shadelab"),
                               scene=f"`{c.request.scene_path}`" if c.request.scene_path else t["scene_default"]))]
    blocks += _task(c, t)
    blocks += _theory(c, t)
    blocks += _result(c, t)
    blocks += _repro(c, t)
    return blocks


def _n(t: Strings, value, src: str) -> Num:
    return Num(t.num(value), src, value)


def _version(c: Content, name: str) -> Num:
    """A library's version, as the report's Versions table and subtitle show it."""
    return Num(c.versions[name], f"versions.{name}", c.versions[name])


def _title_page(c: Content, t: Strings) -> Title:
    from .titlepage import build as title_page

    kind = c.body["kind"]
    return Title(title_page(c.title_page, t, t.kinds.get(kind, kind)), dict(c.title_page))


# ---- 1. the task -------------------------------------------------------------------------
def _task(c: Content, t: Strings) -> list:
    b = c.body
    kind = b["kind"]
    body_rows = [[t["body_kind"], t.kinds.get(kind, kind)]]
    for key, value in b.items():
        if key == "kind":
            continue
        value = [list(v) if isinstance(v, tuple) else v for v in value] if isinstance(value, tuple) else value
        body_rows.append([t.table.get("body_" + key, key), value if isinstance(value, str)
                          else _n(t, value, f"scene.body.{key}")])
    body_text = t["body_text"] if kind == "truncated_elliptic_cone" else t["body_text_other"].format(
        description=t.kind_descriptions.get(kind, kind))
    info = c.info
    accuracy = (_fill(t["accuracy_tolerance"], value=_n(t, c.accuracy["tolerance"], "scene.tessellation.tolerance"))
                if "tolerance" in c.accuracy else
                _fill(t["accuracy_segments"], value=_n(t, c.accuracy["segments"], "scene.tessellation.segments")))
    rows = [[t.table.get("info_" + k, k), _n(t, v, f"info.{k}")] for k, v in info.items()]
    checks = []
    if info.get("tolerance") is not None:
        checks.append([t["check_deviation"], t["yes" if info["max_deviation"] <= info["tolerance"] else "no"]])
    # An inscribed convex polyhedron has at most the body's volume and area; a polyhedral
    # body is its own polyhedron, equal up to rounding (hence the 1e-12).
    for key in ("volume", "area"):
        if info.get(f"true_{key}") is not None:
            inside = info[key] <= info[f"true_{key}"] * (1.0 + 1e-12)
            checks.append([t[f"check_{key}"], t["yes" if inside else "no"]])
    checks.append([t["check_euler"], t["yes" if info.get("euler_characteristic") == 2 else "no"]])
    path = c.request.scene_path or t["untitled"]
    return [
        Heading(1, t["task"], "task"),
        Heading(2, t["goal_heading"]), Para(t["goal"]),
        Heading(2, t["body_heading"]), Para(body_text),
        Table(t["body_heading"], [t["quantity"], t["value"]], body_rows, (3, 2)),
        Heading(2, t["accuracy_heading"]), Para(accuracy), Para(t["certificate_text"]),
        Table("shadelab info --json", [t["quantity"], t["value"]], rows, (3, 2)),
        Table(t["check"], [t["check"], t["value"]], checks, (3, 2)),
        Heading(2, t["scene_file_heading"]),
        Para(t["scene_file_" + c.scene_text_kind].format(path=f"`{path}`" if c.request.scene_path else path)),
        Code(c.scene_text),
    ]


# ---- 2. the theory -----------------------------------------------------------------------
def _equations(eqs, values, t: Strings) -> list:
    """[(LaTeX lines, typst, note)]: each equation in symbols and, where the scene's
    values change it, again with them (one aligned typst equation, two MathML lines)."""
    out = []
    for eq in eqs:
        latex = [eq.latex({}, t.num)]
        lhs, rhs = eq.lhs.split("|")[1], eq.rhs.typst({}, t.num)
        typst = f"{lhs} &= {rhs}"
        if eq.latex(values, t.num) != latex[0]:
            latex.append(eq.latex(values, t.num))
            typst += f" \\ &= {eq.rhs.typst(values, t.num)}"
        out.append((latex, typst, t[eq.note] if eq.note else ""))
    return out


def _theory(c: Content, t: Strings) -> list:
    material = c.material
    values = fm.parameters(material)
    blocks = [Heading(1, t["theory"], "theory"), Para(t["theory_intro"]),
              Math(t["vectors_heading"], _equations([fm.HALF, fm.REFLECT], {}, t))]
    chosen = material["model"]
    if c.user is not None:
        blocks += _user_theory(c, t)
    other = USER_STRINGS[t.lang]["built_in"] if c.user is not None else t["other_model"]
    for model in [m for m in [chosen] + [m for m in MODEL_NAMES if m != chosen] if m != "user"]:
        m = dict(material, model=model)
        title = f"{t.models[model][:1].upper()}{t.models[model][1:]} ({t['chosen'] if model == chosen else other})"
        blocks.append(Math(title, _equations(fm.model_equations(m), values, t)))
    L = c.light
    rows = [[t["param_ka"], _n(t, material["ambient"], "frame.material.ambient")],
            [t["param_kd"], _n(t, material["diffuse"], "frame.material.diffuse")],
            [t["param_ks"], _n(t, material["specular"], "frame.material.specular")],
            [t["param_ia"], _n(t, L["ambient"], "frame.light.ambient")],
            [t["param_id"], _n(t, L["diffuse"], "frame.light.diffuse")],
            [t["param_is"], _n(t, L["specular"], "frame.light.specular")],
            [t["param_position"], _n(t, L["position"], "frame.light.position")],
            [t["param_shininess"], _n(t, material["shininess"], "frame.material.shininess")],
            [t["param_blinn_shininess"], _n(t, fm.parameters(material)["b"], "frame.material.blinn_shininess")],
            [t["param_roughness"], _n(t, material["roughness"], "frame.material.roughness")],
            [t["param_f0"], _n(t, material["f0"], "frame.material.f0")]]
    for key in ("distribution", "geometry", "fresnel", "normalization"):
        rows.append([t["param_" + key], t.names[material[key]]])
    if c.user is not None:  # the file's parameters at the scene's values, as material.user.* gives them
        rows += [[f"{USER_STRINGS[t.lang]['user_row']}: {p['name']}", _n(t, p["value"], p["src"])]
                 for p in c.user["parameters"]]
    blocks += [Heading(2, t["parameters_heading"]), Table(t["parameters_heading"], [t["quantity"], t["value"]],
                                                          rows, (3, 2)),
               Heading(2, t["interp_heading"]), Para(t["interp_text"])]
    return blocks


def _user_theory(c: Content, t: Strings) -> list:
    """The model file: what it computes, its formula line, its parameters at the scene's
    values (with range and description), and its code."""
    u, w = c.user, USER_STRINGS[t.lang]
    rows = [[p["name"], _n(t, p["value"], p["src"]),
             f"[{t.num(p['lo'])}, {t.num(p['hi'])}]", p["description"]] for p in u["parameters"]]
    blocks = [Heading(2, w["user_heading"]),
              Para(w["user_text"].format(file=f"`{u['file']}`", name=u["name"],
                                         terms=w["user_terms"] if u["has_terms"] else "")),
              Code(u["formula"] or w["user_no_formula"])]
    if rows:
        blocks.append(Table(w["user_parameters"], [w["user_parameter"], t["value"], w["user_range"],
                                                   w["user_description"]], rows, (2, 2, 2, 5)))
    blocks += [Heading(2, w["user_code"].format(file=u["file"], digest=u["digest"][:12])), Code(u["source"])]
    return blocks


def _model_label(c: Content, t: Strings, model: str) -> str:
    return c.user["name"] if model == "user" and c.user is not None else t.short_models[model]


# ---- 3. the result -----------------------------------------------------------------------
def _result(c: Content, t: Strings) -> list:
    blocks = [Heading(1, t["result"], "result"),
              Heading(2, t["modes_heading"]),
              Figure(t["modes_heading"], [(f"mode_{m}", t.names[m]) for m in MODES], 3)]
    gw, gh = c.grid_size
    grid = [(f"grid_{m}_{i}", "") for m in c.grid_models for i in INTERPOLATIONS]
    first = grid[0][0]  # every grid frame has the same size: the first one's record says it
    blocks += [Heading(2, t["grid_heading"]),
               Figure(_fill(t["grid_caption"], w=_n(t, gw, f"frames.{first}.width"),
                            h=_n(t, gh, f"frames.{first}.height")), grid, 3,
                      row_labels=[_model_label(c, t, m) for m in c.grid_models],
                      column_labels=[t.names[i] for i in INTERPOLATIONS])]
    blocks += [Heading(2, t["terms_heading"]),
               Figure(t["terms_caption"], [(f"term_{k}", t.names[k]) for k in TERMS], 2, width=0.9)]
    blocks += _lobe(c, t) + _albedo(c, t) + _compare(c, t) + _probe(c, t)
    return blocks


def _lobe(c: Content, t: Strings) -> list:
    theta_v = c.lobe["theta_v"]
    theta_l = c.lobe["theta_l"]
    mirror = theta_v.index(theta_l)
    rows = []
    for label, s in c.lobe["S"].items():
        k = max(range(len(s)), key=s.__getitem__)  # the first of equal maxima
        rows.append([_curve(c, t, label), _n(t, s[k], f"lobe.S.{label}[{k}]"),
                     _n(t, theta_v[k], f"lobe.theta_v[{k}]"), _n(t, s[mirror], f"lobe.S.{label}[{mirror}]")])
    return [Heading(2, t["lobe_heading"]),
            Figure(_fill(t["lobe_caption"], theta_l=_n(t, theta_l, "lobe.theta_l")), [("lobe", "")], 1, width=1.0),
            Table(t["lobe_heading"], [t["curve"], t["lobe_peak"], t["lobe_peak_at"], t["lobe_mirror"]], rows,
                  (3, 2, 2, 2))]


def _albedo(c: Content, t: Strings) -> list:
    theta_v = c.albedo["theta_v"]
    columns = [theta_v.index(a) for a in ALBEDO_ANGLES]
    header = [t["curve"]] + [("θ_V = ", _n(t, theta_v[k], f"albedo.theta_v[{k}]"), "°") for k in columns]
    rows = []
    for label, a in c.albedo["albedo"].items():
        rows.append([_curve(c, t, label)] + [_n(t, a[k], f"albedo.albedo.{label}[{k}]") for k in columns])
    return [Heading(2, t["albedo_heading"]), Figure(t["albedo_caption"], [("albedo", "")], 1, width=0.85),
            Table(t["albedo_heading"], header, rows, (3,) + (2,) * len(columns))]


def _curve(c: Content, t: Strings, label: str) -> str:
    """A lobe or albedo curve's name: the model's, or the model file's NAME."""
    if c.user is not None and label.startswith("user"):
        return c.user["name"]
    return t.models.get(label, label)


def _compare(c: Content, t: Strings) -> list:
    rows = []
    for key, value in c.compare.items():
        shown = _n(t, value, f"compare.{key}") if value is not None else t["compare_identical"]
        rows.append([t["compare_" + key], shown])
    heading, caption = t["compare_heading"], t["compare_caption"]
    if c.user is not None:
        w, family = USER_STRINGS[t.lang], t.short_models[c.user["family"]]
        heading = w["compare_heading_user"].format(name=c.user["name"], family=family)
        caption = w["compare_caption_user"].format(file=c.user["file"], family=family)
    return [Heading(2, heading), Figure(caption, [("compare", "")], 1),
            Table(heading, [t["quantity"], t["value"]], rows, (3, 2))]


# Probe record entries that are words, not numbers (what the values are; Gouraud's three
# vertex records), left to `shadelab probe`: the table holds the numbers.
_PROBE_TEXT = ("formulas", "values", "vertices")


def _probe(c: Content, t: Strings) -> list:
    probes = c.probes
    header = [t["quantity"]] + [f"{i}: {t['probe_reason_' + reason]}" for i, (reason, _) in enumerate(probes, 1)]
    keys = []
    for _, record in probes:
        # The numbers only: the formulas, the "values" note and Gouraud's "vertices" table
        # are not one number a pixel.
        keys += [k for k in record if k not in ("formulas", "values", "vertices") and k not in keys]
    rows = []
    for key in keys:
        if key in _PROBE_TEXT:
            continue
        row = [t.probe.get(key, key)]
        for i, (_, record) in enumerate(probes):
            if key in record:
                row.append(_n(t, record[key], f"probe[{i}].{key}"))
            else:
                row.append(t["probe_miss"] if key != "hit" else t["no"])
        rows.append(row)
    return [Heading(2, t["probe_heading"]), Figure(t["probe_caption"], [("probe_marks", "")], 1, width=0.7),
            Table(t["probe_heading"], header, rows, (2,) + (3,) * len(probes))]


# ---- 4. reproducibility --------------------------------------------------------------------
def _numbers_commands(c: Content) -> str:
    r = c.request
    path = "scene.toml" if r.scene_edited else r.scene_path  # an edited scene: the listing above, saved
    base = "shadelab {cmd}" + (f" {path}" if path else "") + "".join(
        f" --set {a}" for a in r.assignments)
    lines = [base.format(cmd="info") + " --json",
             base.format(cmd="render") + " -o frame.png --frame-json frame.json"]
    lines += [base.format(cmd="probe") + f" --pixel {rec['pixel'][0]},{rec['pixel'][1]} --json" for _, rec in c.probes]
    lines += [base.format(cmd="plot lobe") + " --models all --json",
              base.format(cmd="plot albedo") + " --models all --json",
              base.format(cmd="compare") + "".join(f" --set {k}={v}" for k, v in c.compare_changes[0].items())
              + "".join(f" --b {k}={v}" for k, v in c.compare_changes[1].items()) + " -o compare.png --json"]
    return "\n".join(lines)


def _repro(c: Content, t: Strings) -> list:
    record = c.frame_record
    summary = {k: v for k, v in record.items() if k != "mesh"}
    mesh = record["mesh"]
    versions = [[k, _version(c, k)] for k in c.versions]
    return [
        Heading(1, t["repro"], "repro"),
        Table(t["repro_versions"], [t["quantity"], t["value"]], versions, (1, 1)),
        Heading(2, t["repro_command"]), Code(c.request.command),
        Heading(2, t["repro_numbers"]), Code(_numbers_commands(c)),
        Heading(2, t["repro_frame"]), Para(t["repro_frame_text"]),
        Para(_fill(t["repro_mesh"], **{k: _n(t, len(mesh[k]), f"frame.mesh.{k}#len")
                                       for k in ("positions", "triangles", "polygons")})),
        Code("\n".join(f"{json.dumps(k)}: {json.dumps(v, allow_nan=False)}" for k, v in summary.items())),
        Attachment("frame.json", record_bytes(record), t["repro_frame_attach"]),
    ] + _records(c, t)


def record_bytes(record: dict) -> bytes:
    """A frame record as `render --frame-json` writes it."""
    return json.dumps(record, allow_nan=False).encode("utf-8")


def record_file(name: str) -> str:
    return f"frame_{name}.json"


def set_words(keys: dict) -> str:
    """The --set assignments of ``keys``, as typed on a command line."""
    def value(v):
        return "true" if v is True else "false" if v is False else str(v)

    return " ".join(f"--set {k}={value(v)}" for k, v in keys.items())


def _picture_label(c: Content, name: str, t: Strings) -> str:
    kind, _, rest = name.partition("_")
    if kind == "mode":
        return t.names[rest]
    if kind == "grid":
        model, interp = rest.rsplit("_", 1)
        return f"{_model_label(c, t, model)}, {t.names[interp]}"
    if kind == "term":
        return t.names[rest]
    if kind == "compare":
        return t["repro_compare_picture"].format(side=rest.upper())
    return t["repro_scene_picture"] if name == "scene" else t["repro_probe_picture"]


def _records(c: Content, t: Strings) -> list:
    """Every picture's frame record (`render --set KEYS --frame-json`), attached, and the table
    that lists them with their keys."""
    rows, files = [], []
    for name, (keys, record) in c.records.items():
        label = _picture_label(c, name, t)
        rows.append([label, f"`{set_words(keys)}`" if keys else t["none"], Link(record_file(name), dict(keys))])
        files.append(Attachment(record_file(name), record_bytes(record), label, quiet=True))
    return [Heading(2, t["repro_records"]), Para(t["repro_records_text"]),
            Table(t["repro_records"], [t["repro_picture"], t["repro_keys"], t["repro_file"]], rows, (3, 4.5, 4.5)),
            *files]
