"""Every repository path a comment or a doc names exists (docs/architecture.md). Scans the code
and docs a commit would hold: a path starts with a top-level folder (`training/`, `docs/`…) or is
a root file; `<id>`, `{name}`, `${m}` and globs match any name, `{json,bin}` each alternative,
`public/ik/gp-10` any file of that stem; paths git ignores (runs/, .cache/…) are made at run
time. Beside the repository only `../shared/datasets/` may be named, and a bare NAME.md must be
the repository's own."""

import re
import subprocess
from functools import cache

import pytest

from conftest import REPO

SUFFIXES = (".py", ".ts", ".mts", ".mjs", ".js", ".md", ".sh", ".css", ".html", "package.json", "tsconfig.json")
SELF = "tests/python/test_references.py"  # its examples are broken on purpose
SHARED_ALLOWED = ("../shared/datasets/",)
NOT_PATHS = {("web/src/ui/hooks/test_hook.ts", "bench/probe"): "the decode benchmark's worker session key"}
BARE_DOC = re.compile(r"(?<![\w./\-@$])[A-Z][A-Z0-9_-]*\.md\b")
PLACEHOLDER = r"<[^>]*>|\$\{[^}]*\}|\{[^{},]*\}"


def git(*args: str) -> list[str]:
    try:
        out = subprocess.run(["git", *args, "-z"], cwd=REPO, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as error:
        pytest.skip(f"not a git checkout ({error})")
    return sorted({p for p in out.decode().split("\0") if p})


@cache
def files() -> list[str]:
    """Tracked files and the untracked ones .gitignore lets through, plain files only."""
    paths = set(git("ls-files")) | set(git("ls-files", "--others", "--exclude-standard"))
    return sorted(p for p in paths if (REPO / p).is_file() and not (REPO / p).is_symlink())


@cache
def paths() -> frozenset[str]:
    """Every file and folder of the repository."""
    return frozenset("/".join(p.split("/")[:i]) for p in files() for i in range(1, p.count("/") + 2))


@cache
def token_pattern() -> re.Pattern:
    tracked = git("ls-files")
    starts = ["../shared/"] + sorted({p.split("/")[0] + "/" for p in tracked if "/" in p})
    roots = [re.escape(p) + r"\b" for p in tracked if "/" not in p]
    return re.compile(
        rf"(?<![\w./\-@$])(?:{'|'.join([re.escape(s) for s in starts] + roots)})"
        r"(?:[\w.\-@+<>*/]|\$\{[^}]*\}|\{[^{}\s]*\})*"
    )


def tokens(line: str) -> list[str]:
    """The paths a line names, without `:12` suffixes and trailing punctuation."""
    clean = [
        re.sub(r"(?::\d+(?:-\d+)?)+$", "", m.group(0).rstrip(".,:;-")).rstrip(".,:;-")
        for m in token_pattern().finditer(line)
    ]
    return clean + BARE_DOC.findall(line)


def expand(path: str) -> list[str]:
    m = re.search(r"\{([^{}]*,[^{}]*)\}", path)
    return (
        [path]
        if m is None
        else [p for alt in m.group(1).split(",") for p in expand(path[: m.start()] + alt + path[m.end() :])]
    )


def exists(path: str) -> bool:
    for alternative in expand(path.rstrip("/")):
        parts = re.split(rf"(\*\*/|\*\*|\*|{PLACEHOLDER})", alternative)
        glob = {"**/": "(?:.*/)?", "**": ".*"}
        regex = "".join(glob.get(p, "[^/]*") if i % 2 else re.escape(p) for i, p in enumerate(parts))
        if "." not in alternative.rsplit("/", 1)[-1].lstrip("."):
            regex += r"(?:\.[^/]+)?"  # a stem: gp-10 is gp-10.json and gp-10.bin
        if not any(re.fullmatch(regex, p) for p in paths()):
            return False
    return True


def ignored(names: list[str]) -> set[str]:
    """Those of `names` git ignores (placeholders read as a name)."""
    plain = {re.sub(rf"{PLACEHOLDER}|\*+", "x", n): n for n in names}
    out = subprocess.run(
        ["git", "check-ignore", "--no-index", "--stdin"],
        cwd=REPO,
        input="\n".join(plain),
        capture_output=True,
        text=True,
    ).stdout
    return {plain[line] for line in out.splitlines() if line in plain}


def references() -> list[tuple[str, int, str]]:
    return [
        (f, n, path)
        for f in files()
        if f.endswith(SUFFIXES) and f != SELF
        for n, line in enumerate((REPO / f).read_text(errors="replace").splitlines(), 1)
        for path in tokens(line)
    ]


def broken(refs: list[tuple[str, int, str]]) -> list[str]:
    """`file:line: path` of every reference that does not hold."""
    out, missing = [], []
    for file, line, path in refs:
        if (file, path) in NOT_PATHS:
            continue
        if path.startswith("../"):
            if not path.startswith(SHARED_ALLOWED):
                out.append(f"{file}:{line}: {path} (beside the repository only {', '.join(SHARED_ALLOWED)})")
        elif BARE_DOC.fullmatch(path) and not {path, file.rpartition("/")[0] + "/" + path} & paths():
            out.append(f"{file}:{line}: {path} (not a document of the repository)")
        elif not BARE_DOC.fullmatch(path) and not exists(path):
            missing.append((file, line, path))
    skip = ignored(sorted({p for *_, p in missing}))
    return sorted(out + [f"{f}:{n}: {p}" for f, n, p in missing if p not in skip])


def test_reads_the_references_it_checks():
    assert len(references()) > 500
    assert tokens(
        "see `training/data/pose.py:12`, web/src/ik/prior.ts:3-7. https://x.org/tests/a, ../web/src/x.ts, "
        "`${ROOT}/docs/x`, (DESIGN.md §2) ../shared/tools/x"
    ) == ["training/data/pose.py", "web/src/ik/prior.ts", "../shared/tools/x", "DESIGN.md"]
    assert expand("public/ik/gp-<M>.{json,bin}") == ["public/ik/gp-<M>.json", "public/ik/gp-<M>.bin"]
    for path in (
        "public/ik/gp-<M>.{json,bin}",
        "checkpoints/<id>/weights.pt",
        "public/ik/gp-${m}.json",
        "tests/fixtures/retarget/{name}.bvh",
        "tests/web/**/*.test.ts",
        "public/ik/gp-10",
        "docs/results/",
    ):
        assert exists(path), path
    for path in ("training/pose.py", "public/ik/gp-<M>.{json,txt}", "docs/results/nothing", "public/ik/gp-10.txt"):
        assert not exists(path), path
    assert ignored(["runs/<name>/train.log", "bench/.cache/<name>.mjs", "docs/results.md"]) == {
        "runs/<name>/train.log",
        "bench/.cache/<name>.mjs",
    }
    assert broken(
        [
            ("a.py", 1, "../shared/DESIGN.md"),
            ("a.py", 2, "../shared/datasets/x.tar.xz"),
            ("docs/a.md", 3, "DESIGN.md"),
            ("docs/a.md", 4, "README.md"),
            ("a.py", 5, "training/pose.py"),
        ]
    ) == [
        "a.py:1: ../shared/DESIGN.md (beside the repository only ../shared/datasets/)",
        "a.py:5: training/pose.py",
        "docs/a.md:3: DESIGN.md (not a document of the repository)",
    ]


def test_every_repository_path_named_in_the_code_and_docs_exists():
    bad = broken(references())
    assert not bad, "paths named that do not exist (file:line: path):\n" + "\n".join(bad)


def test_the_exceptions_are_still_named():
    stale = [f"{f}: {p}" for f, p in NOT_PATHS if (f, p) not in {(f, p) for f, _, p in references()}]
    assert not stale, "no file names these any more; remove them from NOT_PATHS:\n" + "\n".join(stale)
