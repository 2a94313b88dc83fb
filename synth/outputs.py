"""What each command writes into its output folder (a :class:`synth.io.Output`).

The same functions serve the command line and notebooks: ``write_solution(Output(path), problem,
solution)`` gives the files of ``synth solve``. Figures are drawn only when ``plots`` is true.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from synth.explore.figures import front_figure, influence_figure, report
from synth.explore.front import LABELS, error_column
from synth.explore.recheck import design_marks
from synth.explore.store import metadata
from synth.explore.table import pareto_points
from synth.manufacture import FORMATS, check_formats
from synth.manufacture import cam as cam_manufacture
from synth.manufacture.writers import markdown, write_csv, write_json, write_xlsx
from synth.optimise.cam import CamSolution, cam_profile_rows, with_units
from synth.optimise.cam import solution_file as cam_solution_file
from synth.optimise.files import solution_file

#: Most rows of a scenario's trace CSV (longer runs are written every k-th servo period).
MAX_TRACE_ROWS = 200_000


def commit(out, write):
    """``write()`` into the staged folder ``out`` and swap it in (returns its path); on any failure the
    staged files are dropped and the previous result stays."""
    try:
        write()
    except BaseException:
        out.abort()
        raise
    return out.commit()


def write_evaluation(out, evaluation, plots: bool = True) -> None:
    """evaluation.json (the --json object), evaluation.md (the report), the figures; of a cam, its profile
    table cam_profile.csv too."""
    out.write_json("evaluation.json", evaluation.to_json())
    out.write_text("evaluation.md", evaluation.report() + "\n")
    if isinstance(evaluation, CamSolution):
        _cam_outputs(out, evaluation, plots)
    elif plots:
        _evaluation_figures(out, evaluation)


def _cam_outputs(out, solution, plots: bool) -> None:
    """cam_profile.csv (angle, lift, pitch radius, the cam surface's point; SI, each column's unit in its name:
    ``angle_rad``, ``lift_m``, ..) and cam.png."""
    out.write_csv("cam_profile.csv", cam_profile_rows(solution))
    if plots:
        from synth.plots import cam_figure  # lazy: matplotlib (start-up time)

        out.write_figure("cam.png", cam_figure(solution))


def _evaluation_figures(out, evaluation) -> None:
    from synth.plots import EVALUATION_PLOTS  # lazy: matplotlib (start-up time)

    for name, make in EVALUATION_PLOTS.items():
        out.write_figure(name, make(evaluation))


def write_solution(out, problem, solution, plots: bool = True, obj=None) -> None:
    """solve.json (``obj``: the --json object when already made), solution.json (a valid problem file with
    the optimum, indented to be read and edited), report.md, the figures."""

    out.write_json("solve.json", solution.to_json() if obj is None else obj)
    if isinstance(solution, CamSolution):
        out.write_json("solution.json", cam_solution_file(problem, solution), indent=2)
        out.write_text("report.md", solution.report() + "\n")
        if solution.design is not None:
            _cam_outputs(out, solution, plots)
        return
    out.write_json("solution.json", solution_file(problem, solution), indent=2)
    out.write_text("report.md", solution.report() + "\n")
    if plots:
        _evaluation_figures(out, solution.evaluation)


def write_scenario(out, result) -> None:
    """<scenario>.json of one finished scenario, its time series <scenario>.trace.csv (SI: s, N, rad, rad/s,
    N*m; for a grid the last cell's) and, for an excitation grid, the cells in <scenario>.csv."""
    out.write_json(f"{result.scenario.name}.json", result.to_json())
    trace = result.to_pandas()
    if len(trace) > MAX_TRACE_ROWS:  # a long run: every k-th servo period, said in the file's first line
        k = -(-len(trace) // MAX_TRACE_ROWS)
        trace = trace.iloc[::k]
        note = f"# every {k}th servo period of {len(result.t)}\n"
    else:
        note = ""
    out.write_text(f"{result.scenario.name}.trace.csv", note + trace.to_csv(float_format="%.9g"))
    if result.grid:
        out.write_csv(f"{result.scenario.name}.csv", list(result.grid))


def write_simulation(out, simulation, plots: bool = True) -> None:
    """simulation.json, report.md and one figure per scenario (the scenarios' own files are written
    as each finishes, by :func:`write_scenario`)."""
    out.write_json("simulation.json", simulation.to_json())
    out.write_text("report.md", simulation.report() + "\n")
    if plots:
        _simulation_figures(out, simulation)


def _simulation_figures(out, simulation) -> None:
    from synth.plots import (  # lazy: matplotlib (start-up time)
        excitation_grid_figure,
        scenario_figure,
    )

    for r in simulation.results:
        make = excitation_grid_figure if r.grid else scenario_figure
        out.write_figure(f"{r.scenario.name}.png", make(r, simulation.problem))


def write_verdict(out, verdict, plots: bool = True) -> None:
    """verification.json, report.md, a Bode plot per loop (bode.png: the loop of the top level) and
    the scenarios' files and figures."""
    out.write_json("verification.json", verdict.to_json())
    out.write_text("report.md", verdict.report() + "\n")
    if verdict.simulation is not None:
        for r in verdict.simulation.results:
            write_scenario(out, r)
    if plots:
        from synth.plots import bode_loop  # lazy: matplotlib (start-up time)

        for name, loop in verdict.loops.items():
            out.write_figure(
                "bode.png" if loop.bandwidth is verdict.bandwidth else f"bode_{name}.png",
                bode_loop(loop.bandwidth, f"{verdict.problem.name}: open loop L = C Gc G ({name} plant)"),
            )
        if verdict.simulation is not None:
            _simulation_figures(out, verdict.simulation)


def write_tuning(out, problem, tuning, plots: bool = True) -> None:
    """tuning.json, controller.toml (a [controller] section to paste), the Bode plot."""
    out.write_json("tuning.json", tuning.to_json())
    out.write_toml("controller.toml", tuning.controller_section())
    if plots:
        from synth.plots import bode_loop  # lazy: matplotlib (start-up time)

        out.write_figure("bode.png", bode_loop(tuning.result, f"{problem.name}: tuned open loop"))


def write_calibration(out, problem, calibration, plots: bool = True) -> None:
    """calibrated.toml (the complete problem with [dynamics] replaced), calibration.json, report.md, the Bode
    plot of the calibrated G1 against the data."""
    from synth.frequency.calibrate import (  # lazy: a process pool, python-control, scipy (start-up time)
        problem_file_table,  # lazy: a process pool, python-control, scipy (start-up time)
    )

    out.write_toml("calibrated.toml", problem_file_table(calibration))
    out.write_json("calibration.json", calibration.to_json(out.target / "calibrated.toml"))
    out.write_text("report.md", calibration.report() + "\n")
    if plots:
        from synth.plots import bode_fit  # lazy: matplotlib (start-up time)

        title = f"{problem.name}: G1 of the calibrated model and {calibration.data_source}"
        out.write_figure("bode.png", bode_fit(calibration.frequency_hz, calibration.target, calibration, title))


def write_identification(out, identification, freq_hz, response, source: str, plots: bool = True) -> None:
    """identification.json, plant.toml (a [plant] section), the Bode plot of data and fit."""
    out.write_json("identification.json", identification.to_json())
    out.write_toml("plant.toml", identification.plant_section(source))
    if plots:
        from synth.plots import bode_fit  # lazy: matplotlib (start-up time)

        out.write_figure("bode.png", bode_fit(freq_hz, response, identification, "data and fit"))


def write_frequency_response(out, data: dict, title: str = "swept sine", plots: bool = True) -> None:
    """frequency_response.csv (what ``synth identify`` reads), .json and its Bode plot."""
    keys = ["frequency_hz", "gain", "phase_deg", "real", "imag"]
    out.write_csv(
        "frequency_response.csv",
        list(zip(*[data[k] for k in keys], strict=False)),
        fieldnames=["frequency", "gain", "phase", "real", "imag"],
    )
    out.write_json("frequency_response.json", {k: [float(x) for x in data[k]] for k in keys})
    if plots:
        from synth.plots import bode_fit  # lazy: matplotlib (start-up time)

        response = np.asarray(data["real"]) + 1j * np.asarray(data["imag"])
        out.write_figure("frequency_response.png", bode_fit(data["frequency_hz"], response, None, title))


def write_sweep(out, result, plots: bool = True) -> None:
    """sweep.parquet (the table), sweep.json (metadata: problem hash, tool version, axes, fronts,
    columns and units), report.md, front.png (with the problem's [design] marked; with --front) and one
    influence_<key>.png per axis."""

    df = result.frame
    meta = metadata(result.plan, df, result.key)
    buf = io.BytesIO()
    df.to_parquet(buf, index=False)
    out.write_bytes("sweep.parquet", buf.getvalue())
    out.write_json("sweep.json", meta)
    out.write_text("report.md", report(df, meta) + "\n")
    if plots:
        problem = result.plan.problem
        error = error_column(df)  # the built error |FE| + H where the sweep minimised it
        marks = design_marks(problem, error)  # the problem's own design (a cam's too), if it has one
        if result.plan.spec.front:  # a grid alone holds the energy at its cap: no front to draw
            out.write_figure(
                "front.png", front_figure(df, marks, f"{problem.name}: {LABELS[error]} against spring energy")
            )
        for ax in result.plan.axes:
            out.write_figure(f"influence_{ax.name}.png", influence_figure(df, ax.key, f"{problem.name}: {ax.key}"))


def write_export(out, result, formats=None) -> dict:
    """sheet.<format> for each of ``formats`` (default all: md, csv, json, xlsx, pdf; a list or a comma-separated
    string) of an ExportResult's parameter sheet; returns format -> the file's path in ``out.target``."""
    from synth.manufacture.pdf import write_pdf  # lazy: matplotlib (start-up time)

    if isinstance(result, cam_manufacture.CamExport):
        return write_cam_export(out, result, formats)
    sheet = result.sheet
    makers = {
        "json": lambda: write_json(sheet),
        "md": lambda: markdown(sheet).encode("utf-8"),
        "csv": lambda: write_csv(sheet),
        "xlsx": lambda: write_xlsx(sheet),
        "pdf": lambda: write_pdf(sheet, result.tolerance.samples),
    }
    files = {}
    for f in check_formats(FORMATS if formats is None else formats):
        out.write_bytes(f"sheet.{f}", makers[f]())
        files[f] = out.target / f"sheet.{f}"
    return files


#: The sheet formats a cam's export writes (sheet.json, .md, .xlsx, .pdf): it has no csv sheet yet.
CAM_FORMATS = ("json", "md", "xlsx", "pdf")


def unwritten_formats(result, formats=None) -> list:
    """The sheet formats asked for (``formats``: as :func:`write_export` takes them) that the export of ``result``
    does not write: a cam's csv (:data:`CAM_FORMATS`); [] for the LSM's."""
    if not isinstance(result, cam_manufacture.CamExport):
        return []
    return [f for f in check_formats(FORMATS if formats is None else formats) if f not in CAM_FORMATS]


def write_cam_export(out, result, formats=None) -> dict:
    """The files of a cam's export (:mod:`synth.manufacture.cam`): cam.dxf (the outline and the followers, mm),
    cam_profile.csv (every lobe's outline points, SI, each column's unit in its name), buildable.json (a problem
    file of the realised cam that ``synth evaluate`` reads) and sheet.json, .md, .xlsx and .pdf where ``formats`` has
    them, each with the parts' fatigue under ``[duty]`` and the tolerance analysis (the cam has no csv sheet yet:
    :func:`unwritten_formats`); returns name -> path."""
    wanted = check_formats(FORMATS if formats is None else formats)
    sheet = result.sheet
    out.write_bytes("cam.dxf", cam_manufacture.drawing(result.design, result.outline, _cam_title(sheet)))
    profile = cam_manufacture.profile_rows(result.outline)  # the CSV's rows are the XLSX's and the PDF's
    out.write_csv("cam_profile.csv", with_units(profile))  # angle_rad, .._m
    out.write_json("buildable.json", cam_manufacture.buildable_file(result), indent=2)
    files = {"dxf": "cam.dxf", "profile": "cam_profile.csv", "problem": "buildable.json"}
    if "json" in wanted:
        clean = {k: v for k, v in result.to_json().items() if k not in ("files", "folder")}  # non-finite: null
        out.write_bytes("sheet.json", write_json(clean))
        files["json"] = "sheet.json"
    if "md" in wanted:
        out.write_text("sheet.md", cam_manufacture.markdown(sheet))
        files["md"] = "sheet.md"
    if "xlsx" in wanted:
        out.write_bytes("sheet.xlsx", cam_manufacture.write_xlsx(sheet, profile))
        files["xlsx"] = "sheet.xlsx"
    if "pdf" in wanted:
        from synth.manufacture.cam.pdf import write_pdf as cam_pdf  # lazy: matplotlib (start-up time)

        out.write_bytes("sheet.pdf", cam_pdf(sheet, profile))
        files["pdf"] = "sheet.pdf"
    return {k: out.target / name for k, name in files.items()}


def _cam_title(sheet: dict) -> str:
    s, c = sheet["sheet"], sheet["cam"]
    return f"{s['problem']}: cam of {c['followers']} lobes, rollers at q = 0; mm; synth {s['tool_version']}"


def sweep_summary(result, folder) -> dict:
    """The ``--json`` object of ``synth sweep`` for a result written to ``folder``: rows, table, pareto
    (the non-dominated points), metadata, computed, resumed, journal."""

    folder = Path(folder)
    df = result.frame
    return {
        "rows": len(df),
        "table": str(folder / "sweep.parquet"),
        "pareto": pareto_points(df),
        "metadata": str(folder / "sweep.json"),
        "computed": result.computed,
        "resumed": result.resumed,
        "journal": str(result.journal.path),
    }
