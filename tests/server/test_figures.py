"""Figures and tables for a paper: an experiment's learning curves and a study's results as SVG that parses with
its text as paths, PDF that pdftoppm renders, PNG; a study's results as a booktabs LaTeX table; the chart's own
query parameters; 422s that say what is allowed and 404s."""

from __future__ import annotations

import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from server_harness import LiveServer, experiment_body, wait_until

from learners.analysis.latex_table import cell

SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def trained(shared_server: LiveServer) -> tuple[LiveServer, int]:
    exp = shared_server.create(experiment_body(name="figure", episodes=60, runs=2, eval_every=30))
    shared_server.wait_status(exp["id"], {"done"}, timeout=120)
    return shared_server, exp["id"]


def figure(server: LiveServer, exp_id: int, fmt: str, **params: str):  # noqa: ANN201
    return server.get(f"/api/experiments/{exp_id}/figures/curves.{fmt}", params=params)


def test_the_svg_parses_names_its_learners_in_their_colours_and_has_no_font_dependent_text(trained) -> None:  # noqa: ANN001
    server, exp_id = trained
    r = figure(server, exp_id, "svg", band="ci95")
    assert r.status_code == 200 and r.headers["content-type"].startswith("image/svg+xml")
    assert f'filename="experiment-{exp_id}-objective.svg"' in r.headers["content-disposition"]
    root = ET.fromstring(r.content)
    assert root.tag == f"{SVG}svg"
    assert not list(root.iter(f"{SVG}text")), "text must be paths: the figure may not depend on installed fonts"
    # One palette: neuro-evolution's line is the colour the dashboard and the command line give it.
    strokes = {e.get("style", "") for e in root.iter(f"{SVG}path")}
    assert any("#d62728" in s for s in strokes) and any("#1f77b4" in s for s in strokes)
    # The same chart, the same bytes (no date, a fixed id salt): a figure can be kept under version control.
    assert figure(server, exp_id, "svg", band="ci95").content == r.content


def test_the_query_shapes_the_figure(trained) -> None:  # noqa: ANN001
    server, exp_id = trained
    everything = figure(server, exp_id, "svg", band="both").content
    one = figure(server, exp_id, "svg", band="both", learners="neuroevolution").content
    assert b"#d62728" in one and b"#1f77b4" not in one
    assert figure(server, exp_id, "svg", band="none").content != everything
    assert figure(server, exp_id, "svg", smooth="1").content != figure(server, exp_id, "svg", smooth="10").content
    assert figure(server, exp_id, "svg", metric="spl").status_code == 200


def test_the_pdf_renders_and_the_png_is_a_png(trained, tmp_path: Path) -> None:  # noqa: ANN001
    server, exp_id = trained
    pdf = figure(server, exp_id, "pdf")
    assert pdf.status_code == 200 and pdf.headers["content-type"] == "application/pdf"
    assert pdf.content.startswith(b"%PDF") and b"/FontFile2" in pdf.content, "fonts embedded as TrueType"
    png = figure(server, exp_id, "png")
    assert png.content.startswith(b"\x89PNG\r\n\x1a\n")
    pdftoppm = shutil.which("pdftoppm")
    if pdftoppm is None:
        if os.environ.get("EVONAV_REQUIRE_PDFTOPPM") == "1":
            pytest.fail("EVONAV_REQUIRE_PDFTOPPM=1 but pdftoppm is missing (.ci/setup.d/50-poppler.sh)")
        pytest.skip("pdftoppm is missing (Debian: apt-get install poppler-utils)")
    (tmp_path / "curves.pdf").write_bytes(pdf.content)
    subprocess.run([pdftoppm, "-png", "-r", "50", str(tmp_path / "curves.pdf"), str(tmp_path / "page")], check=True)
    assert (tmp_path / "page-1.png").stat().st_size > 1000


def test_bad_queries_say_what_is_allowed_and_missing_experiments_are_404(trained) -> None:  # noqa: ANN001
    server, exp_id = trained
    r = figure(server, exp_id, "gif")
    assert r.status_code == 422 and "svg" in r.text and "pdf" in r.text and "png" in r.text
    r = figure(server, exp_id, "svg", learners="neuroevolution,nobody")
    assert r.status_code == 422
    problem = r.json()["detail"][0]
    assert problem["loc"] == ["query", "learners"] and "nobody" in problem["msg"] and "rule-based" in problem["msg"]
    assert figure(server, exp_id, "svg", band="wide").status_code == 422
    assert figure(server, exp_id, "svg", smooth="0").status_code == 422
    assert figure(server, 10**9, "svg").status_code == 404


@pytest.fixture(scope="module")
def study(shared_server: LiveServer) -> tuple[LiveServer, int]:
    body = {
        "name": "figure sweep",
        "base": {"scenario": {"preset": "density"}, "episodes": 20, "runs": 2, "seed": 3, "eval_every": 10,
                 "eval_starts": 1, "learners": [{"kind": "rule-based"}, {"kind": "random", "label": "r_fast"}]},
        "axes": [{"path": "scenario.parameters.obstacles", "values": [0, 5]}],
    }  # fmt: skip
    r = shared_server.post("/api/studies", json=body)
    assert r.status_code == 201, r.text
    study_id = r.json()["id"]
    wait_until(lambda: shared_server.get(f"/api/studies/{study_id}").json()["status"] == "done", 180, "the study")
    return shared_server, study_id


def test_a_studys_results_figure_parses_and_its_latex_table_sets_every_row(study) -> None:  # noqa: ANN001
    server, study_id = study
    svg = server.get(f"/api/studies/{study_id}/figures/results.svg")
    assert svg.status_code == 200 and svg.headers["content-type"].startswith("image/svg+xml")
    root = ET.fromstring(svg.content)
    assert root.tag == f"{SVG}svg" and not list(root.iter(f"{SVG}text"))
    assert "#1f77b4" in svg.text, "rule-based in its colour"
    pdf = server.get(f"/api/studies/{study_id}/figures/results.pdf", params={"metric": "success_rate"})
    assert pdf.status_code == 200 and pdf.content.startswith(b"%PDF")

    tex = server.get(f"/api/studies/{study_id}/results", params={"format": "latex"})
    assert tex.status_code == 200 and tex.headers["content-type"].startswith("application/x-tex")
    text = tex.text
    assert r"\toprule" in text and r"\midrule" in text and r"\bottomrule" in text and "booktabs" in text
    rows = [line for line in text.splitlines() if line.endswith(r"\\") and "learner" not in line]
    results = server.get(f"/api/studies/{study_id}/results").json()["rows"]
    assert len(rows) == len(results) == 4  # a row per point and learner
    assert r"r\_fast" in text, "a label's _ is escaped"
    # Each row is the API's numbers: mean [95% CI] rounded to the interval's precision, and n.
    for line, row in zip(rows, results, strict=True):
        assert line.endswith(f"& {row['n']} & {cell(row)} " + "\\\\"), (line, row)
        assert "[" in cell(row)


def test_a_studys_figure_and_table_refuse_what_is_not_allowed(study) -> None:  # noqa: ANN001
    server, study_id = study
    assert server.get(f"/api/studies/{study_id}/figures/results.jpg").status_code == 422
    r = server.get(f"/api/studies/{study_id}/figures/results.svg", params={"metric": "nonsense"})
    assert r.status_code == 422 and "final_performance" in r.text
    r = server.get(f"/api/studies/{study_id}/results", params={"format": "docx"})
    assert r.status_code == 422 and "latex" in r.text
    assert server.get("/api/studies/999999/figures/results.svg").status_code == 404
    assert server.get("/api/studies/999999/results", params={"format": "latex"}).status_code == 404


def test_curves_smooth_by_tensorboards_exponential_average_when_asked(trained) -> None:  # noqa: ANN001
    import numpy as np

    from learners.analysis.statistics import exponential_average

    server, exp_id = trained
    raw = server.get(f"/api/experiments/{exp_id}/curves", params={"runs": "true"}).json()
    smoothed = server.get(f"/api/experiments/{exp_id}/curves", params={"runs": "true", "ema": 0.8}).json()
    assert smoothed["ema"] == 0.8
    for before, after in zip(raw["learners"], smoothed["learners"], strict=True):
        for run_before, run_after in zip(before["run_values"], after["run_values"], strict=True):
            expected = exponential_average(np.array([run_before["values"]], dtype=float), 0.8)[0]
            np.testing.assert_allclose(run_after["values"], expected)
    both = server.get(f"/api/experiments/{exp_id}/curves", params={"ema": 0.8, "smooth": 5})
    assert both.status_code == 422 and "not both" in both.json()["detail"][0]["msg"]
    assert server.get(f"/api/experiments/{exp_id}/curves", params={"ema": 1}).status_code == 422
    assert figure(server, exp_id, "svg", ema="0.8").status_code == 200
    assert figure(server, exp_id, "svg", ema="0.8", smooth="3").status_code == 422
