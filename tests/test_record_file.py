"""The experiment record (thesis §4.5, SYSID2's SYSIO.DAT/SYSID.DAT): file format and safety."""

import json

import numpy as np
import pytest

from identification.record_file import FORMAT, ExperimentRecord


def _record(n=50):
    rng = np.random.default_rng(0)
    return ExperimentRecord(
        joint="shoulder",
        input_codes=np.where(rng.random(n) > 0.5, 102, -102),
        output_codes=rng.integers(-2048, 2048, n),
        clock_us=25000,
        interval_clocks=2,
        level_v=0.5,
        rotation=17,
        requested_samples=3133,
        output_limit_code=1843,
        stopped_by_limit=True,
        dac_channel=1,
        adc_channel=7,
        date_utc="2026-12-13T04:00:00+00:00",
        twin_parameters={"gear": 400.0, "saturation_v": [12.3, 12.5], "fixture": "shoulder"},
    )


def test_round_trip(tmp_path):
    rec = _record()
    path = rec.save(tmp_path / "r.npz")
    back = ExperimentRecord.load(path)
    assert np.array_equal(back.input_codes, rec.input_codes)
    assert np.array_equal(back.output_codes, rec.output_codes)
    assert back.input_codes.dtype == np.int32
    assert back.meta() == rec.meta()
    assert back.sample_interval_s == pytest.approx(0.05, abs=1e-15)
    assert back.samples == 50
    assert np.allclose(back.input_v, rec.input_codes / 204.8)
    assert back.times_s[-1] == pytest.approx(49 * 0.05)


def test_documented_layout(tmp_path):
    path = _record().save(tmp_path / "r.npz")
    with np.load(path, allow_pickle=False) as data:
        assert set(data.files) == {"format", "input_codes", "output_codes", "meta"}
        assert str(data["format"]) == FORMAT
        meta = json.loads(str(data["meta"]))
    assert meta["clock_us"] == 25000 and meta["interval_clocks"] == 2
    assert meta["rotation"] == 17 and meta["stopped_by_limit"] is True
    assert meta["twin_parameters"]["gear"] == 400.0


def test_never_overwrites_without_flag(tmp_path):
    path = tmp_path / "r.npz"
    path.write_bytes(b"precious")
    with pytest.raises(FileExistsError, match="overwrite"):
        _record().save(path)
    assert path.read_bytes() == b"precious"
    _record().save(path, overwrite=True)
    assert ExperimentRecord.load(path).samples == 50


def test_bad_files_and_fields(tmp_path):
    other = tmp_path / "other.npz"
    np.savez(other, x=np.arange(3))
    with pytest.raises(ValueError, match=FORMAT):
        ExperimentRecord.load(other)
    with pytest.raises(ValueError, match="equal length"):
        ExperimentRecord("body", np.zeros(3), np.zeros(4), 25000, 2, 0.5)
    with pytest.raises(ValueError, match="positive"):
        ExperimentRecord("body", np.zeros(3), np.zeros(3), 0, 2, 0.5)


def _write_csv(path, rec, *, header="time_s,input_code,output_code"):
    t = rec.times_s
    lines = ["# a bench log", header]
    lines += [
        f"{a:.6f},{x},{y}" for a, x, y in zip(t, rec.input_codes, rec.output_codes, strict=True)
    ]
    path.write_text("\n".join(lines) + "\n")


def test_csv_record_reads_back_the_codes_and_the_clock(tmp_path):
    from identification.record_file import load_any, load_csv

    rec = _record()
    _write_csv(tmp_path / "r.csv", rec)
    back = load_csv(tmp_path / "r.csv", "shoulder")
    assert np.array_equal(back.input_codes, rec.input_codes)
    assert np.array_equal(back.output_codes, rec.output_codes)
    assert back.sample_interval_s == pytest.approx(0.05)
    assert back.level_v == pytest.approx(102 / 204.8)
    assert load_any(tmp_path / "r.csv", "shoulder").samples == rec.samples
    with pytest.raises(ValueError, match="needs --joint"):
        load_any(tmp_path / "r.csv")


def test_bad_csv_and_npz_files_are_clear_errors(tmp_path):
    from identification.record_file import load_any, load_csv

    rec = _record()
    _write_csv(tmp_path / "h.csv", rec, header="t,x,y")
    with pytest.raises(ValueError, match="h.csv, line 2: the header must be"):
        load_csv(tmp_path / "h.csv", "body")
    (tmp_path / "j.csv").write_text("time_s,input_code,output_code\n0,1,2\n0.05,1\n")
    with pytest.raises(ValueError, match="three"):
        load_csv(tmp_path / "j.csv", "body")
    (tmp_path / "u.csv").write_text("time_s,input_code,output_code\n0,1,2\n0.05,1,2\n0.2,1,2\n")
    with pytest.raises(ValueError, match="uniform"):
        load_csv(tmp_path / "u.csv", "body")
    (tmp_path / "n.npz").write_text("not a zip")
    with pytest.raises(ValueError, match="n.npz: not a"):
        load_any(tmp_path / "n.npz")
    with pytest.raises(FileNotFoundError):
        load_any(tmp_path / "missing.npz")
    rec.save(tmp_path / "s.npz")
    with pytest.raises(ValueError, match="not the body"):
        load_any(tmp_path / "s.npz", "body")


def test_the_csv_reader_takes_every_12_bit_code_and_refuses_one_past(tmp_path):
    from identification.record_file import load_csv

    head = "time_s,input_code,output_code\n"
    edge = tmp_path / "edge.csv"
    edge.write_text(head + "0.00,-2048,2047\n0.05,2047,-2048\n0.10,0,0\n")
    rec = load_csv(edge, "body")
    assert rec.input_codes.tolist() == [-2048, 2047, 0]
    assert rec.output_codes.tolist() == [2047, -2048, 0]
    past = tmp_path / "past.csv"
    past.write_text(head + "0.00,0,0\n0.05,0,-2049\n")
    with pytest.raises(
        ValueError, match=r"past.csv, line 3: output_code -2049 at sample 2 is outside"
    ):
        load_csv(past, "body")


def test_the_npz_reader_checks_what_the_csv_reader_checks(tmp_path):
    import io
    import json

    from identification.record_file import FORMAT

    rec = _record()
    rec.save(tmp_path / "ok.npz")
    assert ExperimentRecord.load(tmp_path / "ok.npz").samples == rec.samples

    def saved(name, **change):
        arrays = {
            "format": np.array(FORMAT),
            "input_codes": rec.input_codes,
            "output_codes": rec.output_codes,
            "meta": np.array(json.dumps(rec.meta())),
            **change,
        }
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        (tmp_path / name).write_bytes(buf.getvalue())
        return tmp_path / name

    out = rec.output_codes.copy()
    out[3] = 2048
    meta = rec.meta()
    meta["stopped_by_limit"] = "yes"
    for path, problem in (
        (saved("a.npz", output_codes=out), r"a.npz: output_code 2048 at sample 4 is outside"),
        (
            saved("b.npz", input_codes=rec.input_codes.astype(float)),
            r"'input_codes' must be one column of integer",
        ),
        (
            saved("c.npz", meta=np.array(json.dumps(meta))),
            r"meta field 'stopped_by_limit' must be bool",
        ),
        (saved("d.npz", meta=np.array("[1]")), r"'meta' must be a JSON object"),
    ):
        with pytest.raises(ValueError, match=problem):
            ExperimentRecord.load(path)
