"""The README's layout table is the folder list of pkm_dynamics/, and every module is in a stage."""

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "pkm_dynamics"
ROOT_FILES = {"__init__.py", "__main__.py"}


def layout_table():
    text = (REPO / "README.md").read_text()
    block = text[text.index("<!-- layout:begin -->"):text.index("<!-- layout:end -->")]
    return re.findall(r"^\| `(\w+)/` \|", block, flags=re.M)


def stage_folders():
    return sorted(p.name for p in PACKAGE.iterdir()
                  if p.is_dir() and (p / "__init__.py").is_file())


def test_the_readme_table_lists_exactly_the_stage_folders():
    table = layout_table()
    assert len(table) == len(set(table))
    assert sorted(table) == stage_folders()


def test_every_module_lives_in_a_stage_folder():
    loose = sorted(p.name for p in PACKAGE.glob("*.py") if p.name not in ROOT_FILES)
    assert loose == [], f"modules outside the stage folders: {loose}"


def test_the_table_order_is_the_import_contract_order():
    """The README lists the stages bottom-up in the same order as .importlinter's layers (top-down)."""
    contract = (REPO / ".importlinter").read_text()
    block = contract[contract.index("layers ="):].split("\n\n")[0]
    layers = [re.split(r"\s*\|\s*", line.strip()) for line in block.splitlines()[1:] if line.strip()]
    flat = [name for layer in reversed(layers) for name in layer]
    assert sorted(flat) == stage_folders()
    table = layout_table()
    position = {name: k for k, layer in enumerate(reversed(layers)) for name in layer}
    assert [position[n] for n in table] == sorted(position[n] for n in table)


def test_every_source_path_the_docs_name_exists():
    """A moved or deleted module leaves no dangling path in the README or docs/."""
    missing = []
    for doc in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        for path in re.findall(r"(?<![\w/.-])((?:pkm_dynamics|test|bench|tools)/[\w/.-]+\.(?:py|c|h|yaml))\b", doc.read_text()):
            if not (REPO / path).exists():
                missing.append(f"{doc.name}: {path}")
    assert missing == []
