"""The ``grade`` and ``warmup`` sub-commands (registered by cli.py through ``register``)."""
from __future__ import annotations

from pathlib import Path

from ..errors import SceneError, quote

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser("grade", help="grade a submission folder against a rubric (images, meshes and model files)")
    p.add_argument("rubric", metavar="RUBRIC", help="the rubric (TOML); see docs/grading.md")
    p.add_argument("submission", metavar="SUBMISSION_DIR", help="the folder holding the submitted files")
    p.add_argument("--json", metavar="FILE", dest="json_out", help="write Gradescope's results.json here")
    p.add_argument("--html", metavar="FILE", help="write a self-contained HTML report here")
    p.add_argument("--junit", metavar="FILE", help="write JUnit XML here")
    p.add_argument("--references", metavar="DIR", help="cache the references in this folder (made if missing)")
    p.set_defaults(handler=_cmd_grade)

    p = sub.add_parser("warmup", help="compile every rendering kernel ahead (for a grader image's setup)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(handler=_cmd_warmup)


def _outputs(args) -> list[tuple[str, str]]:
    from ..files import same_file

    outs = [(flag, path) for flag, path in (("--json", args.json_out), ("--html", args.html),
                                            ("--junit", args.junit)) if path]
    for i, (flag, path) in enumerate(outs):
        folder = Path(path).parent
        if not folder.is_dir():
            raise SceneError(f"{flag} {quote(path)}: no such folder {quote(str(folder))}")
        if Path(path).is_dir():
            raise SceneError(f"{flag} {quote(path)}: is a folder; give a file name")
        for other_flag, other in outs[:i]:
            if same_file(path, other):
                raise SceneError(f"{flag} {quote(path)}: is the same file as {other_flag}; each output needs its own")
    return outs


def _cmd_grade(args, _load_scene) -> int:
    from ..console import write_stdout
    from ..files import write_files
    from .outputs import html_report, junit_xml, results_json, summary_text
    from .rubric import load_rubric
    from .run import grade

    rubric = load_rubric(args.rubric)
    folder = Path(args.submission)
    if not folder.is_dir():
        raise SceneError(f"SUBMISSION_DIR {quote(args.submission)}: no such folder")
    refs = None
    if args.references:
        refs = Path(args.references)
        if refs.exists() and not refs.is_dir():
            raise SceneError(f"--references {quote(args.references)}: is not a folder")
        try:
            refs.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise SceneError(f"--references {quote(args.references)}: cannot be made ({e.strerror})") from None
    outs = _outputs(args)
    result = grade(rubric, folder, refs, keep_images=bool(args.html))
    makers = {"--json": results_json, "--html": html_report, "--junit": junit_xml}
    write_files([(Path(path), makers[flag](result)) for flag, path in outs])
    write_stdout(summary_text(result))
    return 0 if result.all_passed else 1


def _cmd_warmup(args, _load_scene) -> int:
    import time

    from ..console import write_stdout
    from .warmup import warm_up

    start = time.perf_counter()
    count = warm_up(say=(lambda s: None) if args.quiet else (lambda s: write_stdout(s + "\n")))
    if not args.quiet:
        write_stdout(f"warm: {count} frames drawn, every kernel compiled or loaded, in "
                     f"{time.perf_counter() - start:.1f} s\n")
    return 0
