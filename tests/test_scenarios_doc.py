"""scenarios/README.md documents every key the loader knows (generated table)."""

from pathlib import Path

from relaysim.scenario.keys import all_key_paths
from relaysim.scenario.keys_doc import keys_markdown

README = Path(__file__).parents[1] / "scenarios" / "README.md"


def test_readme_has_the_generated_key_table():
    text = README.read_text()
    assert keys_markdown() in text, "regenerate: relaysim keys (see scenarios/README.md)"


def test_every_key_path_documented():
    text = README.read_text()
    for path in all_key_paths():
        leaf = path.split(".")[-1]
        assert f"{leaf}`" in text, path
