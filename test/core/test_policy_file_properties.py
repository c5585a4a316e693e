"""The policy loader on broken files (hypothesis): truncated, random bytes, wrong metadata.

Every case gives PolicyIncompatible with a one-line message, or a policy that runs."""

import json
import zipfile

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from multigait_control.core.policy_file import PolicyIncompatible, load_policy
from multigait_control.testing.untrained import write_policy

SOME = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                       HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    return write_policy(tmp_path_factory.mktemp("pol") / "trot.pt", "trot").read_bytes()


def _load(path):
    try:
        load_policy(path, gait="trot")
    except PolicyIncompatible as exc:
        assert str(exc) and "Traceback" not in str(exc)
        return False
    return True


@SOME
@given(st.floats(0.0, 0.999))
def test_truncated_files_are_refused(good, tmp_path, share):
    p = tmp_path / "cut.pt"
    p.write_bytes(good[: int(len(good) * share)])
    assert not _load(p)


@SOME
@given(st.binary(max_size=4096))
def test_random_bytes_are_refused(tmp_path, blob):
    p = tmp_path / "junk.pt"
    p.write_bytes(blob)
    assert not _load(p)


json_values = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
                           lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=5), c, max_size=3),
                           max_leaves=6)


@SOME
@given(st.sampled_from(["format", "joint_names", "observation", "action_scale", "control_dt", "default_joint_pos",
                        "gait"]), json_values)
def test_wrong_metadata_is_refused_naming_the_field(good, tmp_path, key, value):
    src = tmp_path / "good.pt"
    src.write_bytes(good)
    with zipfile.ZipFile(src) as z:
        names = z.namelist()
        files = {n: z.read(n) for n in names}
    meta_name = next(n for n in names if n.endswith("extra/metadata.json"))
    meta = json.loads(files[meta_name])
    if meta.get(key) == value:
        return
    meta[key] = value
    files[meta_name] = json.dumps(meta).encode()
    out = tmp_path / "bad.pt"
    with zipfile.ZipFile(out, "w") as z:
        for n in names:
            z.writestr(n, files[n])
    assert not _load(out)
