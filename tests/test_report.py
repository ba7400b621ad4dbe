"""The design report (compfem.report, `compfem report`, `compfem batch --report`): the page's content from a
solved result and from an export folder, the 3-D view's mesh, the CLI's errors, and the page in headless
Chromium (offline: no request leaves the machine)."""

import base64
import contextlib
import io
import json
import os
import re
import select
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

import compfem as cf
from compfem import report, standards
from compfem.units import kpa_to_mmhg

CHROMIUM = Path("/usr/bin/chromium")

#: a short two-zone stocking on a tapering profile (about 20 000 nodes, a sector solve of about a second)
SMALL_STOCKING = """
[[zone]]
name = "ankle"
start_height_mm = 90
end_height_mm = 125
initial_perimeter_mm = 148
course_density_per_mm = 1.467

[[zone]]
name = "calf"
start_height_mm = 125
end_height_mm = 160
initial_perimeter_mm = 170
course_density_per_mm = 1.2

[stocking]
transition_courses = 4

[leg]
shape = "profile"
heights_mm = [60, 105, 200, 250]
girths_mm = [235, 225, 280, 285]

[points]
B = 105
C = 145
"""


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "stocking.toml"
    path.write_text(SMALL_STOCKING)
    return path


@pytest.fixture(scope="module")
def stocking(scene_file):
    return cf.solve(cf.Scene.read(scene_file))


@pytest.fixture(scope="module")
def solved(stocking):
    """The stocking's ReportData (its figures drawn once for the module)."""
    return report.report_data(stocking)


@pytest.fixture(scope="module")
def stocking_page(solved, tmp_path_factory):
    path = report.report_html(solved, tmp_path_factory.mktemp("report") / "report.html")
    return path, path.read_text()


@pytest.fixture(scope="module")
def exported(stocking, tmp_path_factory):
    folder = tmp_path_factory.mktemp("export") / "out"
    stocking.export(folder)
    return folder


def images(page):
    """The decoded bytes of every <img>'s data: URL (AssertionError for an <img> whose src is anything else)."""
    found = re.findall(r"<img\b[^>]*>", page)
    out = []
    for tag in found:
        src = re.search(r'\bsrc="([^"]*)"', tag).group(1)
        assert src.startswith("data:image/png;base64,"), src[:60]
        out.append(base64.b64decode(src.split(",", 1)[1], validate=True))
    return out


def distinct_colours(pixels):
    """The number of distinct RGB colours of an (h, w, 3) uint8 image."""
    packed = pixels.reshape(-1, 3).astype(np.uint32) @ np.array([1 << 16, 1 << 8, 1], np.uint32)
    return len(np.unique(packed))


def assert_png_drawn(content):
    """A PNG that decodes, with pixels of more than one colour (not blank)."""
    from PIL import Image

    assert content.startswith(report.PNG_SIGNATURE)
    pixels = np.asarray(Image.open(io.BytesIO(content)).convert("RGB"))
    assert pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert distinct_colours(pixels) > 20
    assert (pixels < 250).any(axis=2).mean() > 0.02  # not a white page with a speck


def assert_offline(page):
    """Every src and href of the page is inline (a data: URL) or on the page (#...): nothing to fetch."""
    attributes = re.findall(r"""\b(?:src|href)\s*=\s*["']?([^"'\s>]*)""", page, flags=re.IGNORECASE)
    assert all(a.startswith(("data:", "#")) for a in attributes), [a[:60] for a in attributes]
    assert not re.search(r"""\b(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", page, flags=re.IGNORECASE)
    assert "<link" not in page.lower() and "@import" not in page and "url(" not in page


# -- the page's content --------------------------------------------------------------------------

def test_stocking_report_says_the_headline_classes_and_graduation(stocking, stocking_page):
    _, page = stocking_page
    s = stocking.summary()
    pB = s["points"]["B"]["mean_pressure_kpa"]
    assert s["headline_pressure_kpa"] == pB
    assert f"{kpa_to_mmhg(pB):.1f} mmHg</span> = <span class=\"kpa\">{pB:.3f} kPa" in page  # the headline, both units
    for key, check in s["classes"].items():
        if key not in standards.STANDARDS:
            continue
        cls = check["class_at_B"]
        if cls is not None:  # its class and its margin inside the interval
            assert f'<b class="class">class {cls}</b>' in page
            assert f"{check['class_margin_mmhg']:.2f} mmHg inside" in page
        else:  # the one answer of classify and how far from the nearest class
            assert f'<b class="class noclass">{check["class_text"]}</b>' in page
            assert f"{-check['class_margin_mmhg']:.2f} mmHg from the nearest class" in page
        assert report._e(standards.verdict_text(check)) in page
    # this scene: class 2 (France), below I (Germany), I (UK): the answers a designer reads
    assert [check["class_text"] for k, check in s["classes"].items() if k in standards.STANDARDS] == ["2", "below I", "I"]
    for name, point in s["points"].items():
        assert f"<td>{name}</td><td>{point['height_mm']:.0f}</td>" in page
        assert f"<td>{point['mean_pressure_mmhg']:.2f}</td>" in page
    assert report._e(s["model"]["reason"]) in page and f"<td>{s['model']['kind']}</td>" in page
    # the inputs with their units, and the provenance
    assert "<th>initial perimeter (mm)</th>" in page and "<th>course density (/mm)</th>" in page
    assert report.scene_hash(stocking.inputs()) in page
    assert stocking.fabric.yarn.sha256 in page
    assert "Warnings</h2><p>None" in page


def test_every_image_is_an_inline_png_with_drawn_pixels_and_nothing_is_fetched(stocking_page):
    _, page = stocking_page
    found = images(page)
    assert len(found) == 3  # the profile, the unrolled map and the section
    for content in found:
        assert_png_drawn(content)
    assert_offline(page)


def test_a_report_from_an_export_folder_is_the_solved_report_without_solving(stocking, solved, exported, monkeypatch):
    monkeypatch.setattr("compfem.solvers.static.solve", lambda *a, **k: pytest.fail("solved again"))
    read = report.read_export(exported)
    assert read.missing == {}
    assert json.loads(json.dumps(solved.summary)) == read.summary  # result.json holds the summary
    assert read.provenance == solved.provenance
    for name in ("profile", "unrolled", "section"):  # the export's own PNG files
        assert read.figures[name] == (exported / report.FIGURES[name]).read_bytes()
        assert_png_drawn(read.figures[name])
    # fabric.vtu gives the same 3-D view: its points, triangles, colour codes and scale
    assert read.view["clim_kpa"] == solved.view["clim_kpa"]
    assert np.array_equal(read.view["triangles"], solved.view["triangles"])
    assert np.array_equal(read.view["codes"], solved.view["codes"])
    assert np.allclose(read.view["points_mm"], solved.view["points_mm"], atol=1e-4)
    # the page: one file from result.json alone, the same headline
    page = report.render_html(read)
    pB = stocking.summary()["headline_pressure_kpa"]
    assert f"{kpa_to_mmhg(pB):.1f} mmHg" in page and "not solved again" in page


def test_an_export_folder_without_its_pictures_says_what_is_missing(stocking, exported, tmp_path):
    (tmp_path / "result.json").write_bytes((exported / "result.json").read_bytes())
    data = report.read_export(tmp_path / "result.json")
    assert set(data.missing) == {"profile", "unrolled", "section", "view"} and data.figures == {} and data.view is None
    page = report.render_html(data)
    assert "pressure_unrolled.png is not in" in page and "fabric.vtu is not in" in page
    assert images(page) == []


def test_single_zone_report_gives_the_band_mean_and_each_class_with_its_margin(tmp_path):
    res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(perimeter_mm=230))
    page = res.report_html(tmp_path / "zone.html").read_text()
    p = res.mean_pressure_kpa
    assert f"{kpa_to_mmhg(p):.1f} mmHg</span> = <span class=\"kpa\">{p:.3f} kPa" in page
    assert "band mean over the central 30 mm on a leg of perimeter 230 mm" in page
    for key, std in standards.STANDARDS.items():
        cls, margin = std.compression_class(kpa_to_mmhg(p)), std.margin_mmhg(kpa_to_mmhg(p))
        assert cls == res.summary()["compression_classes"][key]
        expected = f"{margin:.2f} mmHg inside" if cls is not None else f"{-margin:.2f} mmHg from the nearest class"
        assert expected in page
    assert "Measuring points" not in page  # a single zone has no graduation
    assert len(images(page)) == 2  # the unrolled map and the section
    for content in images(page):
        assert_png_drawn(content)
    assert_offline(page)


# -- the 3-D view's mesh ---------------------------------------------------------------------------

def grid_tube(columns, rows):
    """A flat grid of quads numbered column by column (TubeMesh.cells' order) on nodes a * (rows + 1) + b."""
    a, b = (g.ravel() for g in np.meshgrid(np.arange(columns), np.arange(rows), indexing="ij"))
    node = lambda a, b: a * (rows + 1) + b  # noqa: E731
    quads = np.column_stack([node(a, b), node(a + 1, b), node(a + 1, b + 1), node(a, b + 1)])
    A, B = np.meshgrid(np.arange(columns + 1), np.arange(rows + 1), indexing="ij")
    points = np.column_stack([A.ravel(), B.ravel(), np.zeros(A.size)]).astype(float)
    return points, quads


def test_view_mesh_thins_a_fine_tube_to_every_kth_row_and_column():
    points, quads = grid_tube(6, 5)
    assert report.element_rows_of(quads) == 5
    view = report.view_mesh(points, quads, np.zeros(len(points)), (0.0, 1.0), element_rows=5, max_quads=9)
    assert view["every"] == 2 and view["quads"] == 9  # columns 0-1, 2-3, 4-5; rows 0-1, 2-3, 4
    corners = view["points_mm"] + view["centre_mm"]
    first = corners[view["triangles"][0]]  # the first coarse quad's triangle (0, 1, 2): (0,0), (2,0), (2,2)
    assert np.array_equal(first[:, :2], [[0, 0], [2, 0], [2, 2]])
    last = corners[view["triangles"][9 - 1]]  # the last coarse quad: columns 4-5, row 4 (one row high)
    assert np.array_equal(last[:, :2], [[4, 4], [6, 4], [6, 5]])
    spanned = corners[view["triangles"]][:, :, :2]
    assert spanned.min() == 0 and spanned[..., 0].max() == 6 and spanned[..., 1].max() == 5  # the whole grid
    assert report.view_mesh(points, quads, np.zeros(len(points)), (0.0, 1.0), element_rows=5)["every"] == 1


def test_view_mesh_codes_pressures_over_the_scale_and_the_ends_below_and_above():
    points, quads = grid_tube(1, 1)
    view = report.view_mesh(points, quads, [-0.1, 0.0, 1.0, 2.6], (0.0, 2.53))
    assert view["codes"].tolist() == [0, 1, 101, 255]  # below, the scale's low end, 1 + 253 x 1.0 / 2.53, above
    assert report.view_mesh(points, quads, [1.0, 3.0, 1.0, 3.0], (1.0, 3.0))["codes"].tolist() == [1, 254, 1, 254]


def test_element_rows_of_a_stocking_tube_are_its_meshs(stocking):
    mesh = stocking.fabric.mesh
    assert report.element_rows_of(mesh.cells.T) == mesh.element_rows
    assert report.element_rows_of(np.roll(mesh.cells.T, 1, axis=0)) is None  # not numbered column by column


def test_units_are_read_from_the_key_names():
    assert report.unit_of("initial_perimeter_mm") == ("initial perimeter", "mm")
    assert report.unit_of("course_density_per_mm") == ("course density", "/mm")
    assert report.unit_of("E_mpa") == ("E", "MPa")
    assert report.unit_of("hoop_tension_n_per_mm") == ("hoop tension", "N/mm")
    assert report.unit_of("nu") == ("nu", "")


# -- the CLI --------------------------------------------------------------------------------------

def test_cli_report_from_an_export_and_from_a_scene(exported, scene_file, stocking, tmp_path):
    out = tmp_path / "from_export.html"
    run = run_cli("report", str(exported), "--out", str(out))
    assert run.returncode == 0, run.stderr
    pB = stocking.summary()["headline_pressure_kpa"]
    assert f"{pB:.3f} kPa" in out.read_text()
    run = run_cli("report", str(scene_file), "--out", str(tmp_path / "solved.html"), "--quiet")
    assert run.returncode == 0, run.stderr
    assert f"{pB:.3f} kPa" in (tmp_path / "solved.html").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["from_export.html", "solved.html"]  # no temporary files


@pytest.mark.parametrize("content, words", [
    (None, "no such file"),
    ("{not json", "not valid JSON"),
    ('{"scene": {}}', "not a compfem result.json"),
    ('[1, 2]', "not a compfem result.json (not a JSON object"),
])
def test_cli_report_refuses_a_bad_result_in_one_line_and_writes_nothing(tmp_path, content, words):
    source = tmp_path / "result.json"
    if content is not None:
        source.write_text(content)
    out = tmp_path / "report.html"
    run = run_cli("report", str(source), "--out", str(out))
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and words in run.stderr and "Traceback" not in run.stderr
    assert not out.exists() and sorted(tmp_path.iterdir()) == ([source] if content is not None else [])


def test_cli_report_refuses_a_bad_output_before_any_work(exported, tmp_path):
    for out, words in ((tmp_path / "nowhere" / "r.html", "does not exist"), (tmp_path / "r.txt", "an .html file")):
        run = run_cli("report", str(exported), "--out", str(out))
        assert run.returncode == 2 and words in run.stderr and run.stderr.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_cli_report_of_a_result_that_did_not_converge_exits_3(exported, tmp_path):
    data = json.loads((exported / "result.json").read_text())
    data["converged"] = False
    (tmp_path / "result.json").write_text(json.dumps(data))
    run = run_cli("report", str(tmp_path / "result.json"), "--out", str(tmp_path / "r.html"))
    assert run.returncode == 3 and "did not converge" in run.stderr
    assert not (tmp_path / "r.html").exists()


def test_a_failed_write_leaves_no_partial_report(solved, tmp_path, monkeypatch):
    data = solved
    (tmp_path / "report.html").write_text("the earlier report")

    def broken(text):
        raise RuntimeError("the page failed half-way")

    monkeypatch.setattr(report, "render_html", lambda d: broken(d))
    with pytest.raises(RuntimeError):
        report.report_html(data, tmp_path / "report.html")
    assert (tmp_path / "report.html").read_text() == "the earlier report"
    monkeypatch.undo()

    real_replace = os.replace
    monkeypatch.setattr(os, "replace", lambda *a: (_ for _ in ()).throw(OSError(28, "No space left on device")))
    with pytest.raises(cf.InputError, match="cannot be written"):
        report.report_html(data, tmp_path / "report.html")
    monkeypatch.setattr(os, "replace", real_replace)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]  # no temporary file left beside it
    assert (tmp_path / "report.html").read_text() == "the earlier report"


# -- a batch's report -------------------------------------------------------------------------------

def test_batch_report_lists_each_row_its_classes_and_plots_the_pressures(tmp_path):
    pd = pytest.importorskip("pandas")
    ral = standards.STANDARDS["ral"]
    frame = pd.DataFrame([
        {"scene": 0, "scene_id": "a", "leg.perimeter_mm": 220.0, "mean_pressure_kpa": 2.0,
         "mean_pressure_mmhg": kpa_to_mmhg(2.0), "compression_class.fr": "1", "compression_class.ral": None,
         "compression_class.uk": "I", "status": "ok", "error": None, "warnings": None},
        {"scene": 1, "scene_id": "b", "leg.perimeter_mm": 240.0, "mean_pressure_kpa": 3.3,
         "mean_pressure_mmhg": kpa_to_mmhg(3.3), "compression_class.fr": "2", "compression_class.ral": "II",
         "compression_class.uk": "II", "status": "ok", "error": None, "warnings": "band mean above 100 mmHg"},
        {"scene": 2, "scene_id": "c", "leg.perimeter_mm": 260.0, "mean_pressure_kpa": None,
         "mean_pressure_mmhg": None, "compression_class.fr": None, "compression_class.ral": None,
         "compression_class.uk": None, "status": "not_converged", "error": "Newton stalled", "warnings": None},
    ])
    page = report.batch_report_html(frame, tmp_path / "batch.html", varied=["leg.perimeter_mm"],
                                    source="plan.toml").read_text()
    assert "<td>2.000</td>" in page and f"<td>{kpa_to_mmhg(2.0):.2f}</td>" in page and "<td>3.300</td>" in page
    # a row without a class says which answer (RAL's gap below I), one with a class names it
    assert f'<b class="class">{ral.classify(kpa_to_mmhg(2.0))}</b>' in page and ral.classify(kpa_to_mmhg(2.0)) == "below I"
    assert '<b class="class">II</b>' in page
    assert "<td>not_converged</td>" in page and "Newton stalled" in page and "band mean above 100 mmHg" in page
    assert "3: 2 ok, 1 not_converged" in page
    (content,) = images(page)
    assert_png_drawn(content)
    assert_offline(page)


def test_cli_batch_report_writes_its_page_beside_the_table_named_after_it(tmp_path):
    pytest.importorskip("distributed")
    plan = tmp_path / "plan.toml"
    plan.write_text('[base.zone]\npreset = "ankle"\n[base.leg]\nperimeter_mm = 230\n'
                    '[vary]\n"leg.perimeter_mm" = [225, 235]\n')
    run = run_cli("batch", str(plan), "--out", str(tmp_path / "t.csv"), "--serial", "--quiet", "--report")
    assert run.returncode == 0, run.stderr
    page = (tmp_path / "t_report.html").read_text()  # not report.html: a design's report there stays
    table = pytest.importorskip("pandas").read_csv(tmp_path / "t.csv")
    for row in table.to_dict("records"):
        assert f"<td>{row['mean_pressure_kpa']:.3f}</td>" in page
    assert len(images(page)) == 1
    run = run_cli("batch", str(plan), "--out", str(tmp_path / "u.csv"), "--serial", "--report",
                  str(tmp_path / "no" / "r.html"))
    assert run.returncode == 2 and "does not exist" in run.stderr and not (tmp_path / "u.csv").exists()


# -- the page in headless Chromium -------------------------------------------------------------------

class DevTools:
    """Headless Chromium driven over the DevTools protocol on a pipe (--remote-debugging-pipe: the browser reads
    commands on fd 3 and writes answers and events on fd 4, each message JSON ended by a NUL byte)."""

    FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
             "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
             "--disable-dev-shm-usage", "--hide-scrollbars", "--window-size=1200,900")

    def __init__(self, user_data_dir, timeout_s=20.0):
        self.timeout_s, self.events, self._buffer, self._id = timeout_s, [], b"", 0
        child_in, self._write = os.pipe()
        self._read, child_out = os.pipe()

        def pipes():  # in the child: its fds 3 and 4 (via fds above 4: a pipe end may be 3 or 4 already)
            a, b = os.dup(child_in), os.dup(child_out)
            os.dup2(a, 3)
            os.dup2(b, 4)
            os.set_inheritable(3, True)
            os.set_inheritable(4, True)

        self.process = subprocess.Popen([str(CHROMIUM), *self.FLAGS, f"--user-data-dir={user_data_dir}",
                                         "--remote-debugging-pipe", "about:blank"], preexec_fn=pipes, close_fds=False,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(child_in)
        os.close(child_out)
        page = next(t for t in self.send("Target.getTargets")["targetInfos"] if t["type"] == "page")
        self.session = self.send("Target.attachToTarget", {"targetId": page["targetId"], "flatten": True})["sessionId"]

    def _message(self, deadline):
        while b"\0" not in self._buffer:
            ready, _, _ = select.select([self._read], [], [], max(deadline - time.monotonic(), 0))
            if not ready:
                raise TimeoutError("Chromium did not answer")
            chunk = os.read(self._read, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed its pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method, params=None, *, page=False):
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if page:
            message["sessionId"] = self.session
        os.write(self._write, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + self.timeout_s
        while True:
            answer = self._message(deadline)
            if answer.get("id") == self._id:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer["result"]
            self.events.append(answer)

    def wait_for(self, method):
        deadline = time.monotonic() + self.timeout_s
        while not any(e.get("method") == method for e in self.events):
            self.events.append(self._message(deadline))

    def evaluate(self, expression):
        answer = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": True},
                           page=True)
        assert "exceptionDetails" not in answer, answer
        return answer["result"].get("value")

    def close(self):
        with contextlib.suppress(Exception):
            self.send("Browser.close")
        try:
            self.process.wait(5)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        os.close(self._read)
        os.close(self._write)


#: in the page: the 3-D view's canvas read back through a 2-D canvas: its size, distinct colours, non-white share
CANVAS_PIXELS = """(() => {
  const view = document.getElementById("view3d");
  const copy = document.createElement("canvas");
  copy.width = view.width; copy.height = view.height;
  const context = copy.getContext("2d");
  context.drawImage(view, 0, 0);
  const pixels = context.getImageData(0, 0, copy.width, copy.height).data;
  const colours = new Set();
  let coloured = 0;
  for (let i = 0; i < pixels.length; i += 4) {
    colours.add((pixels[i] << 16) | (pixels[i + 1] << 8) | pixels[i + 2]);
    if (pixels[i] < 240 || pixels[i + 1] < 240 || pixels[i + 2] < 240) coloured++;
  }
  return {width: copy.width, height: copy.height, colours: colours.size, coloured: coloured / (pixels.length / 4)};
})()"""


#: in the page: a hash of the 3-D view's pixels (gl.readPixels of the preserved drawing buffer)
CANVAS_HASH = """(() => {
  const gl = document.getElementById("view3d").getContext("webgl2") || document.getElementById("view3d").getContext("webgl");
  const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight, pixels = new Uint8Array(4 * w * h);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  let hash = 2166136261;
  for (let i = 0; i < pixels.length; i++) hash = Math.imul(hash ^ pixels[i], 16777619) >>> 0;
  return hash;
})()"""
CANVAS_HASH_AFTER_FRAME = ("new Promise(done => requestAnimationFrame(() => requestAnimationFrame(() => done("
                           + CANVAS_HASH + "))))")


@pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium (Debian's chromium package; .ci/run installs it)")
def test_the_report_in_headless_chromium_draws_everything_offline(stocking, stocking_page, tmp_path):
    from PIL import Image

    path, _ = stocking_page
    started = time.monotonic()
    browser = DevTools(tmp_path / "profile")
    try:
        for domain in ("Network", "Page", "Runtime"):
            browser.send(f"{domain}.enable", page=True)
        browser.send("Page.navigate", {"url": path.resolve().as_uri()}, page=True)
        browser.wait_for("Page.loadEventFired")
        text = browser.evaluate("document.body.innerText")
        decoded = browser.evaluate("Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.naturalHeight])")
        view = browser.evaluate("window.compfemView")
        canvas = browser.evaluate(CANVAS_PIXELS)
        shot = browser.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True}, page=True)
        # the mouse turns the view (a drag) and zooms it (the wheel): each draws a different picture
        box = browser.evaluate("(() => { const c = document.getElementById('view3d'); c.scrollIntoView();"
                               "const r = c.getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; })()")
        pictures = [browser.evaluate(CANVAS_HASH)]
        for kind, dx in (("mousePressed", 0), ("mouseMoved", 120), ("mouseReleased", 120)):
            browser.send("Input.dispatchMouseEvent", {"type": kind, "x": box[0] + dx, "y": box[1], "button": "left",
                                                      "buttons": 0 if kind == "mouseReleased" else 1, "clickCount": 1},
                         page=True)
        pictures.append(browser.evaluate(CANVAS_HASH_AFTER_FRAME))
        browser.send("Input.dispatchMouseEvent", {"type": "mouseWheel", "x": box[0], "y": box[1], "deltaX": 0,
                                                  "deltaY": 400}, page=True)
        pictures.append(browser.evaluate(CANVAS_HASH_AFTER_FRAME))
        requests = [e["params"]["request"]["url"] for e in browser.events if e.get("method") == "Network.requestWillBeSent"]
    finally:
        browser.close()
    pB = stocking.summary()["headline_pressure_kpa"]
    assert f"{kpa_to_mmhg(pB):.1f} mmHg = {pB:.3f} kPa" in text  # the headline, in the DOM's text
    assert "class 2" in text and "below I" in text and "class I" in text  # France, Germany, UK at B
    assert len(decoded) == 3 and all(done and width > 0 and height > 0 for done, width, height in decoded)
    assert view["drawn"] and view["triangles"] == 2 * stocking.fabric.mesh.n_elements
    assert canvas["width"] > 300 and canvas["colours"] > 20 and canvas["coloured"] > 0.1, canvas  # a drawn view
    pixels = np.asarray(Image.open(io.BytesIO(base64.b64decode(shot["data"]))).convert("RGB"))
    assert pixels.shape[0] > 2000 and distinct_colours(pixels) > 100  # the page is not blank
    assert len(set(pictures)) == 3, pictures  # turned, then zoomed out
    assert requests and all(url.startswith(("file:", "data:", "about:")) for url in requests), requests
    assert requests[0] == path.resolve().as_uri()
    assert time.monotonic() - started < 15.0


def test_a_stockings_section_is_the_course_at_B_against_its_local_hoop_balance(stocking):
    """The section plot of a stocking (export.section_pressure): the nodes within half an element of B's height all
    round the leg, and on its round sections N kappa is B's local hoop tension over the radius there: the hoop
    balance at B scaled by girth(B) / girth(z) (Laplace's law, p = N / r)."""
    from compfem.export import section_pressure

    angle, arc, p, n_kappa = section_pressure(stocking)
    B = stocking.points()["B"]
    x = stocking.centred_positions_mm
    row = np.flatnonzero(stocking.band_mask & (np.abs(x[:, 2] - B["height_mm"])
                                               <= 0.5 * stocking.fabric.mesh.node_height_mm + 1e-9))
    assert len(p) == len(row) and len(row) >= stocking.fabric.zone.cells_around  # one course round, at least
    assert np.all(np.diff(angle) >= 0) and angle[0] < 5 and angle[-1] > 355  # sorted, all round the leg
    z = np.sort(x[row, 2])  # the heights of the row's nodes, in the angle's order below
    heights = x[row, 2][np.argsort(np.arctan2(x[row, 1], x[row, 0]) % (2 * np.pi))]
    girth = np.array([stocking.leg.girth_mm(h) for h in heights])
    assert np.allclose(n_kappa, B["hoop_reference_kpa"] * B["girth_mm"] / girth, rtol=1e-6)
    assert z[-1] - z[0] <= stocking.fabric.mesh.node_height_mm.max() + 1e-9
    assert abs(np.mean(p) - B["mean_pressure_kpa"]) <= np.ptp(p)  # its pressures straddle B's band mean


def test_a_results_recorded_provenance_is_shown_beside_the_hashes(exported, tmp_path):
    """The hook for the git commit and the libraries' versions: a result.json's "provenance" table is on the page."""
    from compfem.version import provenance

    data = json.loads((exported / "result.json").read_text())
    data["provenance"] = {"git_commit": "0123456789abcdef0123456789abcdef01234567", "libraries": {"numpy": "2.1.3"}}
    (tmp_path / "result.json").write_text(json.dumps(data))
    read = report.read_export(tmp_path / "result.json")
    assert read.provenance["git_commit"] == data["provenance"]["git_commit"]
    assert read.provenance["scene_sha256"] == report.scene_hash(data["scene"])
    page = report.render_html(read)
    assert "0123456789abcdef0123456789abcdef01234567" in page and "numpy 2.1.3" in page
    assert "not recorded in this result" not in page
    own = report.render_html(report.read_export(exported))  # an export records its own (compfem.version.provenance)
    assert "not recorded in this result" not in own and provenance()["libraries"]["numpy"] in own
    del data["provenance"]  # an older result.json, without one
    (tmp_path / "result.json").write_text(json.dumps(data))
    assert "not recorded in this result" in report.render_html(report.read_export(tmp_path / "result.json"))


def test_a_view_of_more_than_65536_vertices_takes_32_bit_indices():
    points, quads = grid_tube(300, 250)  # 75 000 quads on 75 551 nodes, not thinned without element_rows
    view = report.view_mesh(points, quads, np.ones(len(points)), (0.0, 2.0))
    assert view["every"] == 1 and len(view["codes"]) == 301 * 251
    data = report.ReportData(summary={}, scene={}, view=view)
    payload = json.loads(re.search(r'<script id="view3d-data" type="application/json">(.*?)</script>',
                                   report._view_html(data)).group(1))
    assert payload["wide"] is True
    triangles = np.frombuffer(base64.b64decode(payload["triangles"]), "<u4").reshape(-1, 3)
    assert np.array_equal(triangles, view["triangles"]) and triangles.max() == 301 * 251 - 1
    small = report.view_mesh(*grid_tube(3, 2), np.ones(12), (0.0, 2.0))
    payload = json.loads(re.search(r'type="application/json">(.*?)</script>',
                                   report._view_html(report.ReportData({}, {}, view=small))).group(1))
    assert payload["wide"] is False and len(base64.b64decode(payload["triangles"])) == 2 * small["triangles"].size
