"""Request files (CSV, JSON Lines, Parquet) in; results, summary, plots and manifest out."""

import csv
import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import allocator
from allocator.comparison import RequestFileError, primitive_requests, read_requests, write_comparison
from allocator.comparison.io import file_sha256

TORQUES = [[1.0, 0.0, -2.5], [0.0, 3.0, 0.0], [-4.0, 1.0, 2.0]]
GAZES = [[0.0, 0.0], [15.0, -5.0], [-20.0, 10.0]]


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return path


def write_jsonl(path, records):
    path.write_text("\n".join(json.dumps(r) for r in records) + "\n")
    return path


def records(with_gaze=True, label=True):
    out = []
    for k, (t, g) in enumerate(zip(TORQUES, GAZES)):
        r = {"torque_x": t[0], "torque_y": t[1], "torque_z": t[2]}
        if with_gaze:
            r |= {"gaze_horizontal_deg": g[0], "gaze_vertical_deg": g[1]}
        if label:
            r["label"] = f"r{k}"
        out.append(r)
    return out


@pytest.mark.parametrize("fmt", ["csv", "jsonl", "parquet"])
@pytest.mark.parametrize("with_gaze", [True, False])
def test_every_format_reads_the_same_requests(tmp_path, fmt, with_gaze):
    recs = records(with_gaze)
    path = tmp_path / f"req.{fmt}"
    if fmt == "csv":
        write_csv(path, list(recs[0]), [list(r.values()) for r in recs])
    elif fmt == "jsonl":
        write_jsonl(path, recs)
    else:
        pq.write_table(pa.Table.from_pylist(recs), path)
    req = read_requests(path)
    np.testing.assert_array_equal(req.torques, TORQUES)
    if with_gaze:
        np.testing.assert_array_equal(req.gazes, GAZES)
    else:
        assert req.gazes is None
    assert req.labels == ("r0", "r1", "r2")
    assert req.source == {"kind": "file", "path": str(path), "format": fmt, "sha256": file_sha256(path)}


def test_format_override_and_integers(tmp_path):
    path = write_csv(tmp_path / "req.txt", ["torque_x", "torque_y", "torque_z"], [[1, 2, 3]])
    with pytest.raises(RequestFileError, match="extension"):
        read_requests(path)
    assert read_requests(path, "csv").torques.tolist() == [[1.0, 2.0, 3.0]]
    pq.write_table(pa.table({"torque_x": [1], "torque_y": [2], "torque_z": [3]}), tmp_path / "i.parquet")
    assert read_requests(tmp_path / "i.parquet").torques.tolist() == [[1.0, 2.0, 3.0]]


H = ["torque_x", "torque_y", "torque_z"]
CSV_CASES = [
    # (header, rows, row, column, message fragment)
    (H, [[1, 2, 3], [1, "abc", 3]], 2, "torque_y", "'abc' is not a number"),
    (H, [[1, 2, 3], [1, 2, ""]], 2, "torque_z", "is empty"),
    (H, [[1, 2, 3], [1, 2, 3], ["nan", 2, 3]], 3, "torque_x", "must be finite"),
    (H, [[1, 2]], 1, None, "has 2 fields"),
    (["torque_x", "torque_y"], [[1, 2]], None, "torque_z", "is required"),
    (H + ["torque_w"], [[1, 2, 3, 4]], None, "'torque_w'", "unknown column"),
    (H + ["gaze_horizontal_deg"], [[1, 2, 3, 4]], None, "gaze_vertical_deg", "both gaze columns"),
    (H + ["gaze_horizontal_deg", "gaze_vertical_deg"], [[1, 2, 3, 0, 0], [1, 2, 3, 95, 0]], 2,
     "gaze_horizontal_deg", "outside ±50"),
    (H, [], None, None, "no request rows"),
]


@pytest.mark.parametrize("header,rows,row,column,fragment", CSV_CASES)
def test_malformed_csv_names_row_and_column(tmp_path, header, rows, row, column, fragment):
    path = write_csv(tmp_path / "bad.csv", header, rows)
    with pytest.raises(RequestFileError) as e:
        read_requests(path)
    err = e.value
    assert err.row == row and err.column == column and fragment in str(err)
    if row is not None:
        assert f"row {row} (line {row + 1})" in str(err)
    if column is not None:
        assert f"column {column}" in str(err)


JSONL_CASES = [
    ('{"torque_x": 1, "torque_y": 2, "torque_z": 3}\n{"torque_x": 1, "torque_y": 2}\n', 2, "torque_z", "is missing"),
    ('{"torque_x": 1, "torque_y": 2, "torque_z": 3}\n{"torque_x": 1, "torque_y": 2, "torque_z": true}\n', 2, "torque_z",
     "True is not a number"),
    ('{"torque_x": 1, "torque_y": 2, "torque_z": 3}\n\n{"torque_x": 1, "torque_y": 2, "torque_z": "3"}\n', 2, "torque_z",
     "'3' is not a number"),
    ('{"torque_x": 1, "torque_y": 2, "torque_z": 3}\n{"torque_x": 1, "torque_y": 2, "torque_z": 3\n', 2, None, "not valid JSON"),
    ('[1, 2, 3]\n', 1, None, "must be a JSON object"),
    ('{"torque_x": 1, "torque_y": 2, "torque_z": 3}\n{"torque_x": 1, "torque_y": 2, "torque_z": 3, "tq": 1}\n', 2,
     "'tq'", "unknown column"),
]


@pytest.mark.parametrize("text,row,column,fragment", JSONL_CASES)
def test_malformed_jsonl_names_row_and_column(tmp_path, text, row, column, fragment):
    path = tmp_path / "bad.jsonl"
    path.write_text(text)
    with pytest.raises(RequestFileError) as e:
        read_requests(path)
    assert (e.value.row, e.value.column) == (row, column) and fragment in str(e.value)


def test_malformed_parquet_names_row_and_column(tmp_path):
    p = tmp_path / "nulls.parquet"
    pq.write_table(pa.table({"torque_x": [1.0, 2.0, None], "torque_y": [0.0] * 3, "torque_z": [0.0] * 3}), p)
    with pytest.raises(RequestFileError) as e:
        read_requests(p)
    assert (e.value.row, e.value.column) == (3, "torque_x") and "is empty" in str(e.value)
    p = tmp_path / "text.parquet"
    pq.write_table(pa.table({"torque_x": ["1", "x"], "torque_y": [0.0] * 2, "torque_z": [0.0] * 2}), p)
    with pytest.raises(RequestFileError) as e:
        read_requests(p)
    assert (e.value.row, e.value.column) == (1, "torque_x") and "expected numbers" in str(e.value)
    p = tmp_path / "junk.parquet"
    p.write_bytes(b"not parquet at all")
    with pytest.raises(RequestFileError, match="not a readable Parquet file"):
        read_requests(p)
    with pytest.raises(RequestFileError, match="no such file"):
        read_requests(tmp_path / "missing.csv")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    c = allocator.compare(primitive_requests(1.5), ["pseudo_inverse", "nonnegative_qp", "min_activation"])
    return c, out, write_comparison(c, out, manifest_extra={"note": "test"})


def test_outputs_round_trip(written):
    c, out, files = written
    names = {p.name for p in files}
    assert names == {"results.parquet", "results.csv", "summary.csv", "summary.md", "manifest.json", "tensions.png",
                     "residuals.png", "active_count.png", "attainable_set.png"}
    table = pq.read_table(out / "results.parquet")
    assert table.num_rows == 18
    assert table.schema.field("torque_x").metadata[b"unit"] == "N·mm".encode()
    assert table.schema.field("tension_SO").metadata[b"unit"] == b"N"
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == table.column_names
    for name in ("tension_LR", "residual_norm", "attainable_margin", "internal_load"):
        # CSV numbers are the Parquet numbers exactly (shortest round-trip text).
        assert [float(r[name]) for r in rows] == table.column(name).to_pylist()
    assert [r["status"] for r in rows] == table.column("status").to_pylist()
    with open(out / "summary.csv", newline="") as f:
        summary = list(csv.DictReader(f))
    assert [s["strategy"] for s in summary] == ["pseudo_inverse", "nonnegative_qp", "min_activation"]
    assert float(summary[1]["effort_mean"]) == c.summary["effort_mean"][1]
    assert (out / "summary.md").read_text() == c.summary_markdown()


def test_manifest_records_what_repeats_the_run(written):
    c, out, _ = written
    m = json.loads((out / "manifest.json").read_text())
    assert m["version"] == allocator.__version__ and m["note"] == "test"
    assert m["model"]["content_hash"] == allocator.EyeModel.default().content_hash
    assert m["strategies"][0] == {"label": "pseudo_inverse", "name": "pseudo_inverse", "options": {}}
    assert m["requests"]["suite"] == "primitives" and m["requests"]["params"]["magnitude_Nmm"] == 1.5
    assert m["execution"] == {"engine": "in-process", "partitions": 1, "timing_repeats": 1}
    assert m["timings"]["strategies"]["min_activation"]["total_time_s"] > 0
    assert m["columns"]["torque_x"]["unit"] == "N·mm"
    assert set(m["files"]) == {p.name for p in out.iterdir()}


def test_plots_are_real_pngs(written):
    from PIL import Image

    _, out, _ = written
    for name, min_size in (("tensions.png", (1000, 600)), ("residuals.png", (600, 400)),
                           ("active_count.png", (600, 400)), ("attainable_set.png", (900, 800))):
        path = out / name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        with Image.open(path) as im:
            im.load()
            assert im.format == "PNG" and im.size[0] >= min_size[0] and im.size[1] >= min_size[1], (name, im.size)
            px = np.asarray(im.convert("RGB"))
        assert px.std() > 10  # something was drawn, not a blank canvas


# ------------------------------------------------------------------ files that lab tools and spreadsheets write
EXCEL_HEADER = ["torque_x", "torque_y", "torque_z", "gaze_horizontal_deg", "gaze_vertical_deg", "label"]


def _spreadsheet_text(delimiter, decimal="."):
    lines = [delimiter.join(EXCEL_HEADER)]
    for k, (t, g) in enumerate(zip(TORQUES, GAZES)):
        cells = [repr(float(x)).replace(".", decimal) for x in (*t, *g)] + [f"r{k}"]
        lines.append(delimiter.join(cells))
    return "\r\n".join(lines) + "\r\n"


@pytest.mark.parametrize("delimiter,decimal,bom,suffix", [
    (",", ".", True, ".csv"),      # Excel "CSV UTF-8": a byte-order mark, CRLF
    (";", ",", True, ".csv"),      # Excel CSV in a European locale: semicolons, decimal commas
    (";", ".", False, ".csv"),
    ("\t", ".", False, ".tsv"),    # tab-delimited text
    ("\t", ",", True, ".csv"),     # tab-separated content in a .csv
    ("|", ".", False, ".csv"),
])
def test_spreadsheet_exports_read_as_the_same_requests(tmp_path, delimiter, decimal, bom, suffix):
    path = tmp_path / f"requests{suffix}"
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + _spreadsheet_text(delimiter, decimal).encode())
    got = read_requests(path)
    np.testing.assert_array_equal(got.torques, TORQUES)
    np.testing.assert_array_equal(got.gazes, GAZES)
    assert got.labels == ("r0", "r1", "r2")


def test_a_header_no_delimiter_splits_is_refused_naming_what_was_seen(tmp_path):
    path = tmp_path / "spaces.csv"
    path.write_text("torque_x torque_y torque_z\n1 2 3\n")
    with pytest.raises(RequestFileError) as e:
        read_requests(path)
    assert "does not name the columns" in str(e.value) and "semicolon" in str(e.value)


def test_a_decimal_comma_in_a_comma_file_is_a_field_count_error_not_a_silent_misread(tmp_path):
    path = tmp_path / "comma.csv"
    path.write_text("torque_x,torque_y,torque_z\n1,5,2,3\n")
    with pytest.raises(RequestFileError) as e:
        read_requests(path)
    assert e.value.row == 1 and "4 fields" in str(e.value)


def test_non_utf8_text_is_refused_with_the_byte_and_the_fix(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes("torque_x,torque_y,torque_z,label\n1,2,3,Müller\n".encode("latin-1"))
    with pytest.raises(RequestFileError) as e:
        read_requests(path)
    assert "not UTF-8" in str(e.value) and "CSV UTF-8" in str(e.value)


def test_jsonl_rows_may_omit_optional_keys(tmp_path):
    rows = records()
    del rows[0]["gaze_horizontal_deg"], rows[0]["gaze_vertical_deg"], rows[0]["label"]
    del rows[2]["label"]
    path = write_jsonl(tmp_path / "sparse.jsonl", rows)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    got = read_requests(path)
    np.testing.assert_array_equal(got.torques, TORQUES)
    np.testing.assert_array_equal(got.gazes, [[0.0, 0.0], *GAZES[1:]])  # no gaze: primary position
    assert got.labels == ("", "r1", "")


def test_jsonl_half_a_gaze_in_a_row_is_refused(tmp_path):
    rows = records()
    del rows[1]["gaze_vertical_deg"]
    with pytest.raises(RequestFileError) as e:
        read_requests(write_jsonl(tmp_path / "half.jsonl", rows))
    assert (e.value.row, e.value.column) == (2, "gaze_vertical_deg")
