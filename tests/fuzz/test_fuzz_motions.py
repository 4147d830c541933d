"""Fuzzing the motion readers through ``ocp motion info``: .mot/.sto, .trc,
.c3d, .bvh, .asf/.amc.  Seeds are real files from ../shared/data, read in
place (the long ones cut to their first frames, with counts fixed)."""
from __future__ import annotations

import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import shared_file
from tests.fuzz.harness import EXAMPLES, FUZZ, check_cli, generated, huge, line_starts, mutated

# --------------------------------------------------------------------- seeds


def _sto_seed() -> bytes:
    return shared_file("data", "opensim-models", "gait10dof18musc_walk",
                       "subject01_walk_IK.mot").read_bytes()


def _trc_seed() -> bytes:
    return shared_file("data", "opensim-models", "arm26", "arm26_elbow_flex.trc").read_bytes()


def _bvh_seed(frames: int = 12) -> bytes:
    text = shared_file("data", "bandai-namco-NC", "dataset-1_walk_normal_001.bvh").read_text()
    head, _, rest = text.partition("MOTION")
    lines = rest.strip("\n").splitlines()
    body = [ln for ln in lines[2:] if ln.strip()][:frames]
    return (head + "MOTION\n" + f"Frames: {frames}\n" + lines[1] + "\n" + "\n".join(body)
            + "\n").encode()


def _asf_seed() -> bytes:
    return shared_file("data", "cmu-soccer-kick", "10.asf").read_bytes()


def _amc_seed(frames: int = 6) -> bytes:
    text = shared_file("data", "cmu-soccer-kick", "10_01.amc").read_text()
    cut = re.search(rf"^{frames + 1}\s*$", text, re.M)
    return text[:cut.start()].encode()


@pytest.fixture(scope="module")
def seeds():
    return {"mot": _sto_seed(), "trc": _trc_seed(), "bvh": _bvh_seed(), "asf": _asf_seed(),
            "amc": _amc_seed(),
            "c3d": shared_file("data", "opensim-core", "c3d", "walking2.c3d").read_bytes()}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz_motions")


def _info(folder, name: str, data: bytes, must_fail=False, skeleton: bytes | None = None):
    path = folder / name
    path.write_bytes(data)
    argv = ["motion", "info", path]
    if skeleton is not None:
        asf = folder / "skeleton.asf"
        asf.write_bytes(skeleton)
        argv += ["--skeleton", asf]
    return check_cli(path, *argv, must_fail=must_fail)


def test_the_seeds_are_read(seeds, folder):
    for ext in ("mot", "trc", "bvh", "c3d"):
        assert _info(folder, f"seed.{ext}", seeds[ext]) == 0
    assert _info(folder, "seed.amc", seeds["amc"], skeleton=seeds["asf"]) == 0


# --------------------------------------------------------------------- fixed families
@pytest.mark.parametrize("ext", ["mot", "sto", "trc", "c3d", "bvh", "amc"])
def test_an_empty_file(folder, seeds, ext):
    _info(folder, f"empty.{ext}", b"", must_fail=True,
          skeleton=seeds["asf"] if ext == "amc" else None)


@pytest.mark.parametrize("ext", ["mot", "trc", "c3d", "bvh", "amc"])
def test_a_folder_given_as_the_file(folder, seeds, ext):
    path = folder / f"dir_{ext}.{ext}"
    path.mkdir(exist_ok=True)
    argv = ["motion", "info", path]
    if ext == "amc":
        argv += ["--skeleton", folder / "dir_asf.asf"]
        (folder / "dir_asf.asf").mkdir(exist_ok=True)
    check_cli(path, *argv, must_fail=True)


def _sto_boundaries(seed: bytes) -> list[int]:
    """Every line of the header and the label line: a cut there leaves no data."""
    starts = line_starts(seed)
    labels = seed.index(b"\ntime") + 1
    return [s for s in starts if s <= labels] + [labels + 5]


def test_mot_cut_at_every_header_boundary(folder, seeds):
    for at in _sto_boundaries(seeds["mot"]):
        _info(folder, "cut.mot", seeds["mot"][:at], must_fail=True)


def test_trc_cut_at_every_header_boundary(folder, seeds):
    starts = line_starts(seeds["trc"])
    for at in starts[:6] + [starts[1] + 7, starts[3] + 9]:
        _info(folder, "cut.trc", seeds["trc"][:at], must_fail=True)


def _bvh_boundaries(seed: bytes) -> list[int]:
    """After each hierarchy keyword line and each MOTION header line, and
    inside the frames (fewer rows than 'Frames:' says)."""
    out = []
    for m in re.finditer(rb"^\s*(HIERARCHY|ROOT|JOINT|End Site|OFFSET|CHANNELS|\}|MOTION|Frames:"
                         rb"|Frame Time:)[^\n]*\n", seed, re.M):
        out.append(m.end())
    first_frame = out[-1]
    out += [first_frame + 10, (first_frame + len(seed)) // 2]
    return sorted(set(out))


def test_bvh_cut_at_every_section_boundary(folder, seeds):
    bounds = _bvh_boundaries(seeds["bvh"])
    assert len(bounds) > 50
    for at in bounds:
        _info(folder, "cut.bvh", seeds["bvh"][:at], must_fail=True)


def test_c3d_cut_at_every_block_of_header_and_parameters_and_in_the_data(folder, seeds):
    c3d = seeds["c3d"]
    data_start = 512 * (int.from_bytes(c3d[16:18], "little") - 1)
    for at in list(range(0, data_start + 1, 512)) + [data_start + 100, len(c3d) // 2, len(c3d) - 1]:
        _info(folder, "cut.c3d", c3d[:at], must_fail=True)


def test_asf_cut_at_every_section(folder, seeds):
    asf = seeds["asf"]
    for m in re.finditer(rb"^:", asf, re.M):
        path = folder / "cut.amc"
        path.write_bytes(seeds["amc"])
        sk = folder / "cut.asf"
        sk.write_bytes(asf[:m.start()])
        check_cli(path, "motion", "info", path, "--skeleton", sk, must_fail=True)


def test_huge_and_non_finite_values(folder, seeds):
    for value in (b"1e300", b"-1e308", b"nan", b"inf"):
        _info(folder, "huge.mot", huge(seeds["mot"], value))
        _info(folder, "huge.trc", huge(seeds["trc"], value))
        bvh = seeds["bvh"]
        at = bvh.index(b"Frame Time:")
        at = bvh.index(b"\n", at) + 1
        _info(folder, "huge.bvh", bvh[:at] + re.sub(rb"-?\d+\.\d+", value, bvh[at:]))


def test_swapped_time_column(folder, seeds):
    lines = seeds["mot"].split(b"\n")
    k = next(i for i, ln in enumerate(lines) if ln.startswith(b"time"))
    fields = lines[k].split(b"\t")
    fields[0], fields[4] = fields[4], fields[0]
    lines[k] = b"\t".join(fields)
    _info(folder, "swapped.mot", b"\n".join(lines), must_fail=True)   # time must come first


# --------------------------------------------------------------------- generated
@FUZZ
@given(data=mutated(_sto_seed(), columns=True))
def test_fuzz_mot(tmp_path_factory, data):
    _info(generated(tmp_path_factory, "motions"), "fuzz.mot", data)


@FUZZ
@given(data=mutated(_trc_seed(), columns=True))
def test_fuzz_trc(tmp_path_factory, data):
    _info(generated(tmp_path_factory, "motions"), "fuzz.trc", data)


@FUZZ
@given(data=mutated(_bvh_seed()))
def test_fuzz_bvh(tmp_path_factory, data):
    _info(generated(tmp_path_factory, "motions"), "fuzz.bvh", data)


@FUZZ
@given(data=mutated(_amc_seed()), skeleton=mutated(_asf_seed()))
def test_fuzz_asf_amc(tmp_path_factory, data, skeleton):
    _info(generated(tmp_path_factory, "motions"), "fuzz.amc", data, skeleton=skeleton)


_C3D = shared_file("data", "opensim-core", "c3d", "walking2.c3d").read_bytes()


@st.composite
def _c3d_mutation(draw):
    """Random bytes over the header and parameter blocks (the first 13 of
    512 bytes), a header word set to any value, or a cut anywhere."""
    kind = draw(st.sampled_from(("splice", "word", "cut")))
    if kind == "cut":
        return _C3D[:draw(st.integers(0, len(_C3D)))]
    if kind == "word":
        k = draw(st.integers(0, 11))
        return _C3D[:2 * k] + draw(st.binary(min_size=2, max_size=2)) + _C3D[2 * k + 2:]
    i = draw(st.integers(0, 13 * 512))
    patch = draw(st.binary(min_size=1, max_size=32))
    return _C3D[:i] + patch + _C3D[i + len(patch):]


@settings(FUZZ, max_examples=max(1, EXAMPLES * 3 // 5))   # ezc3d reads the whole 1.3 MB file each time
@given(data=_c3d_mutation())
def test_fuzz_c3d(tmp_path_factory, data):
    _info(generated(tmp_path_factory, "motions"), "fuzz.c3d", data)
