"""The taxonomy registry: contents, user extension and every error it names."""

from pathlib import Path

import pytest

from miga_taxonomy import DESCRIPTOR_FIELDS, TaxonomyError, default_taxonomy, index_map, load_taxonomy


def write(tmp_path: Path, text: str, name: str = "extra.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_default_registry_has_the_design_taxonomy():
    tax = load_taxonomy(use_env=False)
    assert tax.platform_names == ("franka_panda", "ur10", "ur5", "xarm7", "so100", "so101", "koch", "openarm")
    assert tax.type_names == ("parallel_jaw", "three_finger", "soft", "suction", "dexterous")
    assert tax.instances_of_type("parallel_jaw") == (
        "franka_hand",
        "robotiq_2f85",
        "so101_jaw",
        "koch_jaw",
        "openarm_gripper",
    )
    assert tax.instances_of_type("suction") == ("ur10_suction_cup", "cobot_pump", "so101_suction_cup")
    assert tax.type_of("shadow_hand") == "dexterous"
    assert tax.instance_index("robotiq_3f") == 2
    desc = tax.instance("ur10_suction_cup").descriptor()
    assert len(desc) == len(DESCRIPTOR_FIELDS)
    assert desc[DESCRIPTOR_FIELDS.index("contact_suction")] == 1.0
    assert desc[DESCRIPTOR_FIELDS.index("contact_friction")] == 0.0


def test_user_file_adds_an_instance_and_keeps_indices(tmp_path):
    extra = write(
        tmp_path,
        """
[gripper_instance.my_vacuum]
type = "suction"
finger_count = 1
dof = 1
max_aperture_m = 0.04
mass_kg = 0.2
max_force_n = 50.0
contact = "suction"
""",
    )
    base = load_taxonomy(use_env=False)
    tax = load_taxonomy([extra], use_env=False)
    assert tax.instance_names[: len(base.instance_names)] == base.instance_names
    assert tax.instance_names[-1] == "my_vacuum"
    assert tax.instances_of_type("suction") == (*base.instances_of_type("suction"), "my_vacuum")


def test_env_var_extends_default(tmp_path, monkeypatch):
    extra = write(tmp_path, "[platform.my_arm]\ndof = 6\nreach_m = 0.9\npayload_kg = 5.0\n")
    monkeypatch.setenv("MIGA_TAXONOMY_PATH", str(extra))
    assert "my_arm" in default_taxonomy().platform_names
    monkeypatch.delenv("MIGA_TAXONOMY_PATH")
    assert "my_arm" not in default_taxonomy().platform_names


def test_unknown_name_lists_known_names():
    tax = load_taxonomy(use_env=False)
    with pytest.raises(TaxonomyError, match="unknown gripper instance 'robotiq_9f'.*franka_hand"):
        tax.instance_index("robotiq_9f")
    with pytest.raises(TaxonomyError, match="unknown platform 'kuka'.*ur10"):
        tax.platform("kuka")


def test_duplicate_name_across_files_is_an_error(tmp_path):
    extra = write(
        tmp_path,
        '[gripper_instance.franka_hand]\ntype = "parallel_jaw"\nfinger_count = 2\ndof = 1\n'
        'max_aperture_m = 0.08\nmass_kg = 0.7\nmax_force_n = 70.0\ncontact = "friction"\n',
    )
    with pytest.raises(TaxonomyError, match="duplicate gripper instance name 'franka_hand'"):
        load_taxonomy([extra], use_env=False)


def test_duplicate_key_inside_one_file_is_an_error(tmp_path):
    extra = write(tmp_path, "[platform.a]\ndof = 6\nreach_m = 1.0\npayload_kg = 1.0\n[platform.a]\ndof = 7\n")
    with pytest.raises(TaxonomyError, match="not a valid TOML registry"):
        load_taxonomy([extra], use_env=False)


def test_dangling_type_is_an_error(tmp_path):
    extra = write(
        tmp_path,
        '[gripper_instance.magnet]\ntype = "magnetic"\nfinger_count = 1\ndof = 1\n'
        'max_aperture_m = 0.05\nmass_kg = 0.5\nmax_force_n = 100.0\ncontact = "friction"\n',
    )
    with pytest.raises(TaxonomyError, match="dangling type 'magnetic'.*parallel_jaw"):
        load_taxonomy([extra], use_env=False)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[robots.a]\n", "unknown table"),
        ("[platform.a]\ndof = 6\nreach_m = 1.0\n", "missing field"),
        ("[platform.a]\ndof = 6\nreach_m = 1.0\npayload_kg = 1.0\ncolour = 1\n", "unknown field"),
        ("[platform.a]\ndof = -1\nreach_m = 1.0\npayload_kg = 1.0\n", "positive number"),
        (
            '[gripper_instance.g]\ntype = "soft"\nfinger_count = 2\ndof = 1\nmax_aperture_m = 0.1\n'
            'mass_kg = 0.1\nmax_force_n = 1.0\ncontact = "glue"\n',
            "valid: friction, suction, compliant",
        ),
    ],
)
def test_malformed_entries_are_errors(tmp_path, text, message):
    with pytest.raises(TaxonomyError, match=message):
        load_taxonomy([write(tmp_path, text)], use_env=False)


def test_missing_file_is_an_error(tmp_path):
    with pytest.raises(TaxonomyError, match="does not exist"):
        load_taxonomy([tmp_path / "nope.toml"], use_env=False)


def test_index_map_maps_by_name_and_rejects_unknown():
    assert index_map(["b", "a"], ["a", "b", "c"]) == [1, 0]
    with pytest.raises(TaxonomyError, match=r"\['z'\] are not in the target vocabulary"):
        index_map(["a", "z"], ["a", "b"], kind="gripper instance")


def test_substep_vocabulary_is_append_only_and_described():
    """Indices keep their meaning: the first labels stay where they were; every label is described."""
    tax = load_taxonomy(use_env=False)
    vocab = tax.substep_vocabulary()
    first = ["unsegmented", "injected_drop", "early_release", "approach", "descend", "grasp", "lift", "hold"]
    assert vocab[: len(first)] == first
    assert len(set(vocab)) == len(vocab)
    assert {"seal", "push_to_edge", "draw_out", "return_home"} <= set(vocab)  # expert labels
    descriptions = tax.substep_descriptions()
    assert list(descriptions) == vocab
    assert all(d.strip() for d in descriptions.values()), [
        k for k, d in descriptions.items() if not d.strip()
    ]
