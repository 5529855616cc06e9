"""compliant.SkillDB: the database `compliant fit --db`, `compliant run` and `compliant skills`
use; skills stored from Python read back bit for bit by the CLI and the other way round."""

import json

import numpy as np
import pytest

import compliant
from conftest import DEMOS, run_cli


def skill(n=12, name=None):
    d = compliant.Demonstration.from_csv(DEMOS / "draw_line.csv")
    return compliant.fit(d, config={"basis": {"type": "gaussian", "n": n}}, name=name)


def test_add_list_load_round_trip(tmp_path):
    path = tmp_path / "skills.db"
    with pytest.raises(compliant.DatabaseError, match="no skill database at"):
        compliant.SkillDB(path)
    assert not path.exists()
    db = compliant.SkillDB(path, create=True)
    assert len(db) == 0 and db.names() == [] and "draw_line" not in db
    s = skill()
    assert db.add(s, tags=["demo", "line"]) is True
    # The same skill again (same source hash) is a no-op.
    assert db.add(s) is False
    assert db.names() == ["draw_line"] and "draw_line" in db and len(db) == 1
    assert db.tags("draw_line") == ["demo", "line"]
    (row,) = db.list()
    assert row["name"] == "draw_line" and row["dofs"] == ["u", "v", "n"]
    assert row["n_basis"] == 12 and row["trials"] == 0 and row["tags"] == ["demo", "line"]
    assert db.list(tag="demo") == [row] and db.list(task="other") == []
    back = compliant.SkillDB(path).load("draw_line")
    assert back.to_json() == s.to_json()
    assert np.array_equal(back.weights, s.weights)


def test_a_different_skill_of_the_same_name_is_refused(tmp_path):
    db = compliant.SkillDB(tmp_path / "s.db", create=True)
    db.add(skill(12))
    before = db.load("draw_line").to_json()
    with pytest.raises(compliant.DatabaseError) as e:
        db.add(skill(13))
    assert "draw_line" in str(e.value)
    assert db.load("draw_line").to_json() == before
    with pytest.raises(compliant.DatabaseError, match="no skill named `nope`"):
        db.load("nope")


def test_cli_and_python_share_the_database(compliant_cli, tmp_path):
    path = tmp_path / "shared.db"
    out = tmp_path / "cli.json"
    code, _, err = run_cli(
        compliant_cli, "fit", "--demo", str(DEMOS / "draw_line.csv"), "--out", str(out), "--db", str(path)
    )
    assert code == 0, err
    db = compliant.SkillDB(path)
    assert db.load("draw_line").to_json() == compliant.Skill.load(out).to_json()
    db.add(skill(12, name="from_python"), tags=["py"])
    code, listing, err = run_cli(compliant_cli, "skills", "list", "--db", str(path), "--json")
    assert code == 0, err
    assert json.loads(listing) == db.list()


def test_a_file_that_is_not_a_database(tmp_path):
    p = tmp_path / "junk.db"
    p.write_text("not sqlite")
    with pytest.raises(compliant.DatabaseError, match="junk.db"):
        compliant.SkillDB(p)
    assert p.read_text() == "not sqlite"
