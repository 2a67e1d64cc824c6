"""Maps: the text format, the bundled maps and every kind of malformed map; and hostile ones (mutated,
random, huge, wrongly encoded): a valid Map, or a MapError with a line and a column, nothing else."""
import contextlib
import signal
import textwrap
import time
from pathlib import Path

import pytest
from properties import HealthCheck, given, settings, st

import navmem
import navmem_lab
from navmem import MapError, NavmemError, load_map, parse_map

PAPER_KINDS = {
    "corridor": {2, 4, 6, 8, 10, 12, 13, 15, 17, 18},
    "curve": {1, 3, 9, 11, 16},
    "three_way": {7, 14},
    "four_way": {5},
}


def connected(m):
    graph = m.region_graph()
    seen, todo = {m.labels[0]}, [m.labels[0]]
    while todo:
        for nb in graph[todo.pop()]:
            if nb not in seen:
                seen.add(nb)
                todo.append(nb)
    return seen == set(m.labels)


def test_paper_map_has_the_papers_regions_exactly():
    m = load_map("paper")
    assert len(m.regions) == 18
    for kind, labels in PAPER_KINDS.items():
        assert {int(r.label) for r in m.regions if r.kind == kind} == labels, kind
    assert sorted(int(lab) for lab in m.labels) == list(range(1, 19))


@pytest.mark.parametrize("name", sorted(navmem.bundled_maps()))
def test_bundled_maps_are_connected_with_dead_ends_only_as_dead_end_tiles(name):
    m = load_map(name)
    assert connected(m)
    graph = m.region_graph()
    for reg in m.regions:
        assert len(graph[reg.label]) == len(reg.openings) >= (1 if reg.kind == "dead_end" else 2)
        for nb in graph[reg.label]:
            assert reg.label in graph[nb]                          # openings meet both ways
    assert (name == "maze") == any(reg.kind == "dead_end" for reg in m.regions)    # the paper's have none


def test_the_maze_is_bigger_with_dead_ends_alike_regions_and_real_choices():
    m = load_map("maze")
    assert len(m.regions) >= 30 and m.count()["dead_end"] >= 6
    assert len(set(m.palettes) - {"stone"}) == 1                    # alike, as the paper's
    crossings = [r for r in m.regions if len(r.openings) >= 3]
    assert len(crossings) >= 8
    assert max(len(m.route(a.label, b.label)) - 1 for a in m.regions for b in m.regions) >= 15


def test_dead_end_tiles_in_both_spellings_by_hand():
    box, ascii_ = parse_map("╶╴\n"), parse_map("[]\n")
    assert box.tiles == ascii_.tiles == ("╶╴",) and (box.grid == ascii_.grid).all()
    assert [(r.kind, r.openings) for r in box.regions] == [("dead_end", "E"), ("dead_end", "W")]
    assert parse_map("n\nu").tiles == ("╷", "╵")
    s = navmem.MapSettings(cell_size=0.5, cells_per_tile=5, corridor_cells=1)
    m = parse_map("[]", settings=s)             # ╶ open east only: its middle cell (2, 2) and the arm east
    free = {(int(r), int(c)) for r, c in zip(*(m.grid[:5, :5] == 0).nonzero())}
    assert free == {(2, 2), (2, 3), (2, 4)}
    assert navmem.class_of_region(parse_map("[]\npalettes:\n* sand"), "1", "E") == "dead end"
    err = error("[-\n")                                        # a corridor that runs off the edge
    assert "'─' opens to the east, off the edge" in str(err)
    err = error("n\n|\n.")                                    # a dead end can close what a corridor opens
    assert (err.line, err.column) == (2, 1) and str(err).endswith("is one of │ └ ┘ ├ ┤ ┴ ┼ ╵")


def test_at_least_three_bundled_maps_including_a_small_and_an_ambiguous_one():
    maps = {name: load_map(name) for name in navmem.bundled_maps()}
    assert {"paper", "loop", "tmaze"} <= set(maps)
    assert len(maps["loop"].regions) < len(maps["paper"].regions)
    assert len(set(maps["tmaze"].palettes) - {"stone"}) == 1        # every wall alike


def test_ascii_spelling_compiles_to_the_same_grid_as_box_drawing():
    box = parse_map("┌─┬─┐\n│.│.│\n├─┼─┤\n│.│.│\n└─┴─┘\n")
    ascii_ = parse_map("F-T-7\n|.|.|\nE-+-3\n|.|.|\nL-^-J\n")
    assert box.tiles == ascii_.tiles
    assert (box.grid == ascii_.grid).all()


def test_occupancy_grid_of_a_corridor_tile_by_hand():
    s = navmem.MapSettings(cell_size=0.5, cells_per_tile=5, corridor_cells=1)
    m = parse_map("┌┐\n└┘", settings=s)
    assert m.grid.shape == (10, 10)
    # The tile at the bottom left (└, open N and E): its corridor cell (2, 2),
    # the arm north (rows 3-4 at column 2) and the arm east (columns 3-4 at row 2).
    free = {(int(r), int(c)) for r, c in zip(*(m.grid[:5, :5] == 0).nonzero())}
    assert free == {(2, 2), (3, 2), (4, 2), (2, 3), (2, 4)}
    assert m.region_at(1.2, 1.2).tile == "└"
    assert m.region_at(3.7, 3.7).tile == "┐"
    assert m.region_at(-1, 0) is None


def test_labels_palettes_comments_crlf_and_bom():
    text = ("\ufeff# a comment\r\nlayout:\r\nF-7  # top row\r\n|.|\r\nL-J\r\n\r\nlabels:\r\n"
            "a b c\r\nd . e\r\nf g h\r\npalettes:\r\n* stone\r\nb brick\r\n")
    m = parse_map(text.encode("utf-8"))
    assert m.labels == ("a", "b", "c", "d", "e", "f", "g", "h")
    assert m.region("b").palette == "brick" and m.region("h").palette == "stone"
    assert m.region("e").kind == "corridor" and m.region("a").kind == "curve"


def test_unlabelled_regions_are_numbered_in_reading_order():
    m = parse_map("F7\nLJ")
    assert m.labels == ("1", "2", "3", "4")
    assert len({r.palette for r in m.regions}) == 4                 # each its own palette by default


def test_route_and_doors():
    m = load_map("paper")
    assert m.route(1, 16) == ["1", "18", "7", "8", "9", "10", "14", "15", "16"]
    x, y = m.door(5, 6)
    assert (x, y) == pytest.approx((3.6, 4.5))
    assert m.neighbours(5) == {"N": m.region(13), "E": m.region(12), "S": m.region(4), "W": m.region(6)}


def error(text, **kw):
    with pytest.raises(MapError) as info:
        parse_map(text, name="bad", source="bad.txt", **kw)
    return info.value


@pytest.mark.parametrize("text, line, column, words", [
    ("F-x\n|.|\nL-J", 1, 3, "found 'x'"),
    ("F 7\n|.|\nL-J", 1, 2, "found a space"),
    ("F-7\n|.\nL-J", 2, 3, "has 2 tiles but the first row (line 1) has 3"),
    ("F-7\n|.|\nL|J", 3, 1, "'└' opens to the east but its neighbour '│' (line 3, column 2) is closed"),
    ("F-7\n|.|\nL..", 2, 3, "'│' opens to the south but its neighbour '.'"),
    ("-", 1, 1, "opens to the east, off the edge of the map"),
    ("  F-7\n  |.|\n  L-J\n  L-J", 4, 3, "'└' opens to the north but its neighbour '└' (line 3, column 3) is closed towards it; a tile there that opens to the south is one of │ ┌ ┐ ├ ┤ ┬ ┼ ╷"),
    ("F-7\n|.|\nL-J\nlabels:\n1 2 3\n4 . 5\n6 7 1", 7, 5, "label '1' is given twice: first at line 5, column 1"),
    ("F-7\n|.|\nL-J\nlabels:\n1 2 3\n4 . 5\n6 7 .", 7, 5, "the tile '┘' at line 3, column 3 has no label"),
    ("F-7\n|.|\nL-J\nlabels:\n1 2 3\n4 9 5\n6 7 8", 6, 3, "label '9' is given for an empty tile"),
    ("F-7\n|.|\nL-J\nlabels:\n1 2 3\n4 . 5", 6, 1, "the labels block has 2 rows but the layout has 3"),
    ("F-7\n|.|\nL-J\nlabels:\n1 2 3\n4 . 5\n6 7 8\n9 9 9", 8, 1, "the labels block has 4 rows but the layout has 3"),
    ("F-7\n|.|\nL-J\n  labels:", 4, 3, "the labels block has 0 rows but the layout has 3"),
    ("F-7\n|.|\nL-J\nlabels:\n1 2 3\n4 5\n6 7 8", 6, 3, "has 2 entries but row 2 of the layout has 3 tiles"),
    ("F-7\n|.|\nL-J\ncolours:\n1 red", 4, 1, "unknown block 'colours:'"),
    ("F-7\n|.|\nL-J\npalettes:\n1 tartan", 5, 3, "unknown palette 'tartan'; the palettes are brick"),
    ("F-7\n|.|\nL-J\npalettes:\n12 brick", 5, 1, "no region is labelled '12'"),
    ("F-7\n|.|\nL-J\npalettes:\n1", 5, 1, "expected 'LABEL PALETTE'"),
    ("...\n...", 1, 1, "only empty tiles"),
    ("F-7\n|.|\f\nL-x", 3, 3, "found 'x'"),                       # a form feed does not end a line
    ("F-7\r|.|\rL-x", 3, 3, "found 'x'"),                          # old Mac line ends do
    ("F-7\n|.|\nL-J\nlabels: 1 2 3", 4, 1, "a block header stands alone on its line"),
    ("F-7\n|.|\nL-J\nlayout:\nF-7", 4, 1, "'layout:' must come first"),
    ("F-7\n|.|\nL-J\nlabels:\n1 2 3\n4 . 5\n6 7 *", 7, 5, "'*' cannot be a label"),
    ("F-7\n|.|\nL-J\npalettes:\n1 brick\n1 sand", 6, 1, "the palette of '1' is given twice: first at line 5, column 1"),
])
def test_malformed_maps_say_what_and_where(text, line, column, words):
    err = error(text)
    assert (err.line, err.column) == (line, column)
    assert words in str(err)
    assert str(err).startswith("bad.txt, line")


@pytest.mark.parametrize("data, line, column, words", [
    (b"", 1, 1, "the map has no tiles"),
    (b"# only a comment\n\n", 1, 1, "the map has no tiles"),
    (b"# no tiles after\n layout:\n", 2, 2, "the map has no tiles"),
    (b"F-7\x00\x01\x02", 1, 4, "binary data (a NUL byte at offset 3)"),
    ("F-7\n|\u00e9\x00".encode(), 2, 3, "binary data (a NUL byte at offset 7)"),      # columns count characters
])
def test_empty_and_binary_files(data, line, column, words):
    err = error(data)
    assert (err.line, err.column) == (line, column) and words in str(err)


def test_a_byte_order_mark_in_text_is_ignored_and_a_path_is_pointed_to_load_map(tmp_path):
    assert parse_map("\ufeffF-7\n|.|\nL-J").tiles == load_map("loop").tiles
    with pytest.raises(navmem.NavmemError, match="use load_map"):
        parse_map(tmp_path / "x.txt")


def test_a_huge_file_is_refused_before_it_is_read(tmp_path):
    big = tmp_path / "big.txt"
    big.write_bytes(b"-" * (navmem.MAX_MAP_BYTES + 1))
    with pytest.raises(navmem.NavmemError, match="a map is a small text file"):
        load_map(big)


def test_doors_only_join_neighbours():
    with pytest.raises(navmem.NavmemError, match="regions 1 and 16 are not neighbours"):
        load_map("paper").door(1, 16)


def test_wrong_encoding_is_located():
    err = error(b"F-7\n|\xff|\nL-J")
    assert (err.line, err.column) == (2, 2) and "not UTF-8" in str(err)


def test_load_by_name_and_by_path(tmp_path):
    path = tmp_path / "mine.txt"
    path.write_text("F-7\n|.|\nL-J\n", encoding="utf-8")
    assert load_map(path).name == "mine"
    assert load_map(str(path)).tiles == load_map("loop").tiles
    with pytest.raises(navmem.NavmemError, match="not a bundled map .*paper.*and no such file"):
        load_map("nowhere")
    bad = tmp_path / "bad.txt"
    bad.write_text("F-7\n|.|\nL-7\n", encoding="utf-8")
    with pytest.raises(MapError, match=r"bad\.txt, line 2, column 3: '│' opens to the south but its neighbour '┐'"):
        load_map(bad)


def test_unknown_label_lists_the_labels():
    with pytest.raises(navmem.NavmemError, match="has no region '99'; its labels are 1, 2, 3, 4, 5, 6"):
        load_map("paper").region(99)


@pytest.mark.parametrize("kwargs, words", [
    ({"cell_size": -0.2}, "MapSettings.cell_size = -0.2 is out of range"),
    ({"cells_per_tile": 9, "corridor_cells": 4}, "difference must be even"),
    ({"corridor_cells": 9}, "MapSettings.corridor_cells = 9 is out of range: it must be an integer in [1, 7]"),
    ({"cells_per_tile": 2.5}, "must be an integer"),
])
def test_map_settings_out_of_range(kwargs, words):
    with pytest.raises(navmem.NavmemError) as info:
        navmem.MapSettings(**kwargs)
    assert words in str(info.value)


def test_the_guide_map_example_compiles():
    guide = (Path(navmem.__file__).resolve().parent / "docs" / "guide" / "maps.rst").read_text(encoding="utf-8")
    block = textwrap.dedent(guide.split("   # my map: a comment", 1)[1].split("\n\n", 1)[0])
    m = parse_map(block, name="guide")
    assert len(m.regions) == 13 and m.region(7).palette == "brick" and m.region(1).palette == "sand"


def test_installed_layout_finds_navmem_maps_not_a_foreign_maps_package(tmp_path):
    """Installed, navmem.py sits in site-packages beside other people's packages."""
    import shutil
    import subprocess
    import sys
    root = Path(navmem.__file__).resolve().parent
    site = tmp_path / "site-packages"
    (site / "maps").mkdir(parents=True)
    (site / "maps" / "__init__.py").write_text("")                 # somebody else's "maps"
    shutil.copy(root / "navmem.py", site / "navmem.py")
    shutil.copytree(root / "maps", site / "navmem_maps")
    code = "import navmem; print(sorted(navmem.bundled_maps()), navmem.bundled_maps()['paper'].parent.name)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["['loop',", "'maze',", "'paper',", "'paper-painted',", "'tmaze']", "navmem_maps"]


TILE_CHARS = "".join(navmem.TILES) + "".join(navmem.ASCII_TILES) + ".#: \n\t\r*x1"


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.text(alphabet=TILE_CHARS, max_size=80), st.binary(max_size=80),
                 st.lists(st.sampled_from(["F-7", "|.|", "L-J", "labels:", "palettes:", "1 2 3", "4 . 5",
                                           "6 7 8", "* sand", "2 brick", "layout:", "# c", "", "T^+"]),
                          max_size=12).map("\n".join)))
def test_any_text_is_a_map_or_a_located_map_error(text):
    try:
        m = parse_map(text)
    except MapError as err:
        assert str(err).startswith("<map>")
        assert err.line is None or (err.line >= 1 and (err.column is None or err.column >= 1))
    else:
        assert m.regions and m.grid.shape == (m.rows * 9, m.cols * 9)


def test_a_map_error_survives_a_trip_to_a_worker_process():
    import pickle
    try:
        navmem.parse_map("layout:\n-x\n", source="bad.txt")
    except navmem.MapError as err:
        back = pickle.loads(pickle.dumps(err))
        assert str(back) == str(err) and (back.line, back.column, back.source) == (err.line, err.column, "bad.txt")
    else:
        raise AssertionError("the map should be refused")


# -- hostile maps: a valid Map, or a MapError with a line and a column; nothing else ---

@contextlib.contextmanager
def time_limit(seconds):
    """Fail, rather than hang, when the block takes longer than ``seconds`` (SIGALRM: POSIX)."""
    def expire(signum, frame):
        raise TimeoutError(f"still running after {seconds} s: a hang")
    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


BUNDLED = [p.read_text(encoding="utf-8") for p in navmem.bundled_maps().values()]
GLYPHS = list(navmem.TILES) + list(navmem.ASCII_TILES) + list(".#:* \t1é") + ["\x00", "\x0b", "\x0c", "\u2028",
                                                                                 "\ufeff", "\U0001F600", "²"]
any_char = st.one_of(st.sampled_from(GLYPHS), st.characters())


def lines_of(draw, text):
    lines = text.split("\n")
    return lines, draw(st.integers(0, len(lines) - 1))


def insert_char(draw, text):
    i = draw(st.integers(0, len(text)))
    return text[:i] + draw(any_char) + text[i:]


def delete_char(draw, text):
    i = draw(st.integers(0, max(0, len(text) - 1)))
    return text[:i] + text[i + 1:]


def replace_char(draw, text):
    i = draw(st.integers(0, max(0, len(text) - 1)))
    return text[:i] + draw(any_char) + text[i + 1:]


def break_join(draw, text):
    """A tile swapped for another tile: its sides no longer meet its neighbours'."""
    spots = [i for i, ch in enumerate(text) if ch in navmem.TILES or ch in navmem.ASCII_TILES]
    if not spots:
        return text
    i = draw(st.sampled_from(spots))
    return text[:i] + draw(st.sampled_from(list(navmem.TILES) + list(navmem.ASCII_TILES) + ["."])) + text[i + 1:]


def ragged_row(draw, text):
    lines, k = lines_of(draw, text)
    cut = draw(st.integers(0, len(lines[k]) + 3))
    lines[k] = lines[k][:cut] if cut <= len(lines[k]) else lines[k] + "-" * (cut - len(lines[k]))
    return "\n".join(lines)


def shuffle_lines(draw, text):
    lines, k = lines_of(draw, text)
    what = draw(st.sampled_from(["delete", "duplicate", "swap"]))
    if what == "delete":
        del lines[k]
    elif what == "duplicate":
        lines.insert(k, lines[k])
    else:
        j = draw(st.integers(0, len(lines) - 1))
        lines[k], lines[j] = lines[j], lines[k]
    return "\n".join(lines)


def mangle_labels(draw, text):
    """A label dropped, added, doubled, made '.', or '*'; or the labels: header lost or doubled."""
    lines, k = lines_of(draw, text)
    tokens = lines[k].split()
    what = draw(st.sampled_from(["drop", "add", "double", "dot", "star", "header"]))
    if what == "header":
        lines = [ln for ln in lines if ln.strip() != "labels:"] if draw(st.booleans()) else lines + ["labels:"]
    elif tokens:
        j = draw(st.integers(0, len(tokens) - 1))
        if what == "drop":
            del tokens[j]
        elif what == "add":
            tokens.insert(j, draw(st.sampled_from(["99", "x", ".", "1"])))
        elif what == "double":
            tokens.insert(j, tokens[j])
        else:
            tokens[j] = "." if what == "dot" else "*"
        lines[k] = " ".join(tokens)
    return "\n".join(lines)


def huge(draw, text):
    """Multi-megabyte: the map repeated, or one endless comment."""
    if draw(st.booleans()):
        return text * (navmem.MAX_MAP_BYTES // max(1, len(text)) + 2)
    return text + "\n# " + "x" * (3 * navmem.MAX_MAP_BYTES)


MUTATIONS = [insert_char, delete_char, replace_char, break_join, ragged_row, shuffle_lines, mangle_labels]


@st.composite
def hostile_maps(draw):
    """(what parse_map or load_map is given, and whether through a file): a bundled map, mutated,
    encoded one way or another, perhaps with random bytes in it."""
    text = draw(st.sampled_from(BUNDLED))
    for _ in range(draw(st.integers(0, 4))):
        text = draw(st.sampled_from(MUTATIONS))(draw, text)
    if draw(st.sampled_from(range(40))) == 39:           # now and then (integers(0, n) would favour 0)
        text = huge(draw, text)
    encoding = draw(st.sampled_from(["str", "utf-8", "utf-8-sig", "utf-16", "utf-16-le", "utf-16-be",
                                     "latin-1", "cp1252"]))
    data = text if encoding == "str" else text.encode(encoding, errors="replace")
    if encoding != "str" and draw(st.integers(0, 4)) == 0:            # random bytes somewhere
        i = draw(st.integers(0, len(data)))
        data = data[:i] + draw(st.binary(min_size=1, max_size=8)) + data[i:]
    return data, draw(st.booleans())


def assert_map_or_located_error(data, through_file, folder):
    source = "<map>"
    try:
        with time_limit(10):
            if through_file:
                path = folder / "hostile.txt"
                path.write_bytes(data.encode("utf-8", errors="surrogatepass") if isinstance(data, str) else data)
                source = str(path)
                m = navmem.load_map(path)
            else:
                m = navmem.parse_map(data)
    except MapError as err:
        message = str(err)
        assert err.line is not None and err.line >= 1 and err.column is not None and err.column >= 1, message
        assert message.startswith(f"{source}, line {err.line}, column {err.column}: "), message
        assert "\n" not in message and len(message) < 1000, message
        return None
    # A valid map: its pieces fit together, and it survives the round trip model files use.
    assert m.regions and m.grid.shape == (m.rows * 9, m.cols * 9)
    assert m.rows * m.cols <= navmem.MAX_MAP_TILES
    for reg in m.regions:
        assert m.region(reg.label) is reg and set(m.neighbours(reg)) == set(reg.openings)
    repr(m)
    again = navmem.parse_map(navmem_lab.model_files.map_text(m))
    assert again.tiles == m.tiles and again.labels == m.labels
    assert [r.palette for r in again.regions] == [r.palette for r in m.regions]
    return m


@settings(max_examples=250, deadline=3000, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(hostile_maps())
def test_a_mutated_map_is_a_map_or_an_error_with_line_and_column(tmp_path_factory, case):
    data, through_file = case
    assert_map_or_located_error(data, through_file, tmp_path_factory.getbasetemp())


@settings(max_examples=150, deadline=3000)
@given(st.one_of(st.binary(max_size=300), st.text(max_size=300)), st.booleans())
def test_random_bytes_and_text_are_a_map_or_an_error_with_line_and_column(tmp_path_factory, data, through_file):
    assert_map_or_located_error(data, through_file, tmp_path_factory.getbasetemp())


def test_a_bundled_map_in_utf16_with_its_mark_is_the_same_map():
    for text in BUNDLED:
        a, b = navmem.parse_map(text), navmem.parse_map(text.encode("utf-16"))
        assert a.tiles == b.tiles and a.labels == b.labels and (a.grid == b.grid).all()


@pytest.mark.parametrize("make, words", [
    (lambda: "F-7\n|.|\nL-J\n" * 400_000, "line 250001, column 1: the map goes on past 1,000,000 "),
    (lambda: ("F-7\n|.|\nL-J\n# " + "x" * 3_000_000).encode(), "line 4, column 999989: the map goes on past "),
    (lambda: "-" * 3_000_000, "line 1, column 1000001: the map goes on past 1,000,000 "),
    (lambda: "\n".join(["F" + "-" * 98 + "7"] + ["|" + "." * 98 + "|"] * 100), "grows past 10,000 tiles"),
])
def test_a_huge_map_fails_fast_with_where_it_went_too_far(make, words, tmp_path):
    text = make()
    for through_file in (False, True):
        t0 = time.perf_counter()
        with pytest.raises(MapError, match=words) as info:
            if through_file:
                (tmp_path / "huge.txt").write_bytes(text if isinstance(text, bytes) else text.encode())
                navmem.load_map(tmp_path / "huge.txt")
            else:
                navmem.parse_map(text)
        assert time.perf_counter() - t0 < 2.0
        assert info.value.line >= 1 and info.value.column >= 1


def test_a_large_valid_map_still_compiles():
    side = 100                                            # 100 x 100 = MAX_MAP_TILES
    rows = ["F" + "T" * (side - 2) + "7"] + ["E" + "+" * (side - 2) + "3"] * (side - 2) + ["L" + "^" * (side - 2) + "J"]
    m = navmem.parse_map("\n".join(rows))
    assert len(m.regions) == side * side


@pytest.mark.parametrize("data, line, column, words", [
    ("F-7\n|.|\nL-J".encode("utf-16-le"), 1, 2, "binary data"),            # UTF-16 without its mark
    (b"\xff\xfeF\x00-\x00\n\x00|\x00\x00\xd8", 2, 2, "UTF-16 text is damaged"),
    ("# café\nF-7\n|.|\nL-J".encode("latin-1"), 1, 6, "byte 0xe9 is not UTF-8"),
    ("F-7\n|²|\nL-J", 2, 2, "found '²'"),
])
def test_wrong_encodings_are_located(data, line, column, words):
    with pytest.raises(MapError, match=words) as info:
        navmem.parse_map(data)
    assert (info.value.line, info.value.column) == (line, column)


def test_labels_of_any_script_sort_and_name_without_a_crash():
    m = navmem.parse_map("F7\nLJ\nlabels:\n² ٣\n10 a")
    assert m.labels == ("²", "٣", "10", "a")
    with pytest.raises(NavmemError, match="has no region 'zz'; its labels are 10, a, ², ٣"):
        m.region("zz")


def test_parse_map_refuses_what_is_no_text():
    for thing in (None, 42, ["F-7"]):
        with pytest.raises(NavmemError, match="takes the text of a map"):
            navmem.parse_map(thing)


def test_side_towards_names_the_opening_onto_a_neighbour_and_none_elsewhere():
    m = navmem.load_map("paper")
    for reg in m.regions:
        for side, other in m.neighbours(reg).items():
            assert m.side_towards(reg, other) == side and m.side_towards(reg.label, other.label) == side
    assert m.side_towards("6", "5") == "E" and m.side_towards("6", "16") is None
