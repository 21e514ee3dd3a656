"""``make tables`` (benchmarks/book_tables.py): the pages' generated section is put in, replaced
in place and left alone outside its markers; every chapter's page has a table entry."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

bt = pytest.importorskip("book_tables")


def test_every_chapter_has_an_entry_with_the_books_numbers_and_a_stand_in():
    assert {t.chapter for t in bt.TABLES} == set(range(1, 8))
    ids = [t.id for t in bt.TABLES]
    assert len(ids) == len(set(ids))
    for t in bt.TABLES:
        assert t.book and t.stand_in and t.title, t.id
    book = {t.id: t.book for t in bt.TABLES}
    assert "| M9 | NRBFG | 0.335 | 95 |" in book["3.4"]  # transcribed from the seed
    assert "| NRFT | 29 | 96% | 0.94 | 0.27 | 0.15 |" in book["5.2"]


def test_the_section_is_appended_then_replaced_in_place(tmp_path, monkeypatch):
    monkeypatch.setattr(bt, "PAGES", tmp_path)
    page = tmp_path / "ch9.md"
    page.write_text("# Chapter 9\n\nHand-written text.\n")
    tabs = [bt.Table("9.1", 9, "t", "book", "ours", lambda: ("", "")),
            bt.Table("9.2", 9, "u", "book", "ours", lambda: ("", ""))]  # fmt: skip
    block = "<!-- book-table {0} -->\n{1}\n<!-- /book-table {0} -->"
    bt.write_page(9, {"9.1": block.format("9.1", "first")}, tabs)
    text = page.read_text()
    assert text.startswith("# Chapter 9\n\nHand-written text.\n")
    assert text.count(bt.BEGIN) == 1 and text.count("## The book's tables beside ours") == 1
    assert text.index(bt.BEGIN) < text.index("first") < text.index(bt.END)
    # one table regenerated (--only): it is replaced, the other added, nothing else moves
    page.write_text(text + "\nAfter the section.\n")
    bt.write_page(9, {"9.1": block.format("9.1", "second"), "9.2": block.format("9.2", "b")},
                  tabs)  # fmt: skip
    text = page.read_text()
    assert "first" not in text and text.index("second") < text.index("\nb\n") < text.index(bt.END)
    assert text.count("## The book's tables beside ours") == 1
    assert text.rstrip().endswith("After the section.")
    again = text
    bt.write_page(9, {"9.2": block.format("9.2", "b")}, tabs)
    assert page.read_text() == again  # idempotent


def test_an_unknown_table_id_is_a_clear_error(capsys):
    assert bt.main(["--only", "9.9"]) == 2
    assert "unknown table id" in capsys.readouterr().err
