"""Which coordinates are metres: gait2392's "coupled" pelvis translations
(a MultiplierFunction around their LinearFunction) are lengths like the
default model's translational ones (ocp.model.types.Model.is_length)."""
from ocp.model import load_model

from tests.conftest import shared_file

TRANSLATIONS = ("pelvis_tx", "pelvis_ty", "pelvis_tz")


def test_gait2392_pelvis_translations_are_lengths_though_coupled():
    m = load_model(shared_file("data", "opensim-models", "models", "gait2392_subject01_simbody.osim"))
    assert {m.coordinate(c).motion_type for c in TRANSLATIONS} == {"coupled"}   # OpenSim's word
    assert all(m.is_length(c) for c in TRANSLATIONS)
    angles = [c for c in m.independent_coordinates if c not in TRANSLATIONS]
    assert len(angles) == 20 and not any(m.is_length(c) for c in angles)


def test_the_default_model_agrees_with_its_motion_types():
    m = load_model("default")
    for c in m.independent_coordinates:
        assert m.is_length(c) == (m.coordinate(c).motion_type == "translational"), c
