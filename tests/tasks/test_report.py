"""The mission report page: built live or from a tick log, self-contained, and driven in a real browser
(Debian's chromium through Selenium and chromium-driver)."""

import json
import pathlib
import re

import numpy as np
import pytest

from bt_nodes.display import SYMBOL
from bt_nodes.ticklog import read_tick_log
from tasks.cleanup import DEMONSTRATIONS
from tasks.cli import main
from tasks.report.timeline import Timeline

SYNTHETIC = sorted(str(p) for p in DEMONSTRATIONS.glob("synthetic_*.json"))


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """The default mission, run once with a report, a tick log and a recording."""
    out = tmp_path_factory.mktemp("report")
    code = main(["mission", "cleanup", "--report", str(out / "run.html"), "--tree-log", str(out / "run.jsonl"), "--quiet"])
    assert code == 0
    return out


@pytest.fixture(scope="module")
def deadlock_run(tmp_path_factory):
    """The 2 s deadlock of the synthetic demonstrations, with a tick log and a folder of frames."""
    out = tmp_path_factory.mktemp("deadlock")
    code = main(["mission", "cleanup", "--demos", *SYNTHETIC, "--tree-log", str(out / "run.jsonl"),
                 "--record", str(out / "frames"), "--quiet"])
    assert code == 1
    return out


def _data(page: pathlib.Path) -> dict:
    text = page.read_text(encoding="utf-8")
    return json.loads(re.search(r'<script type="application/json" id="data">(.*?)</script>', text, re.S).group(1).replace("<\\/", "</"))


def test_the_page_is_self_contained_and_small(default_run):
    page = default_run / "run.html"
    text = page.read_text(encoding="utf-8")
    assert page.stat().st_size < 5_000_000
    assert not re.search(r'<(script|link|img)[^>]+(src|href)="(https?:)?//', text)  # nothing fetched from a network
    assert "url(http" not in text and "@import" not in text
    data = _data(page)
    assert [(s["subtask"], s["outcome"], s["reason"]) for s in data["spans"]] == [
        ("cereal_bars", "failure", "not visible"), ("soy_milk", "success", ""), ("cereal_bars", "success", ""), ("rusk", "success", "")]
    assert len(data["frames"]) >= 80 and {"overview", "head"} <= set(data["frames"][0])
    assert data["summary"]["objects_in_box"] and data["structure"]["precedence"] == [["soy_milk", "rusk"]]


def test_the_timeline_agrees_with_the_mission_attempts(default_run, capsys):
    timeline = Timeline.from_records(read_tick_log(default_run / "run.jsonl"))
    assert main(["mission", "cleanup", "--json"]) == 0
    attempts = json.loads(capsys.readouterr().out)["attempts"]
    assert [(s.subtask, s.outcome, s.reason, s.arms) for s in timeline.spans] == [
        (a["subtask"], a["status"], a["reason"], a["hand"]) for a in attempts]
    for span, a in zip(timeline.spans, attempts):
        assert span.end == pytest.approx(a["sim_time"], abs=0.05)


def test_report_from_a_tick_log(default_run, tmp_path, capsys):
    out = tmp_path / "again.html"
    assert main(["report", str(default_run / "run.jsonl"), "-o", str(out)]) == 0
    assert "4 attempts, 0 frames" in capsys.readouterr().out
    data = _data(out)
    assert len(data["spans"]) == 4 and data["summary"]["success"] is True
    assert [s["name"] for s in data["structure"]["subtasks"]] == ["cereal_bars", "soy_milk", "rusk"]
    assert data["structure"]["precedence"] == [["soy_milk", "rusk"]]


def test_report_from_a_tick_log_and_its_recording(deadlock_run, tmp_path, capsys):
    out = tmp_path / "deadlock.html"
    assert main(["report", str(deadlock_run / "run.jsonl"), "--record", str(deadlock_run / "frames"), "-o", str(out)]) == 0
    data = _data(out)
    recorded = len(list((deadlock_run / "frames").glob("frame_*.png")))
    assert len(data["frames"]) == -(-recorded // 2)  # every other frame of 10 per second: 5 per second
    assert [f["t"] for f in data["frames"][:3]] == [0.0, 0.2, 0.4]
    assert [(s["outcome"], s["reason"]) for s in data["spans"]] == [("failure", "not visible")] * 3
    assert data["summary"]["success"] is False and data["summary"]["message"].startswith("deadlock: cereal_bars failed 3 times")


@pytest.mark.parametrize("argv, message", [
    (["{tmp}/missing.jsonl", "-o", "{tmp}/r.html"], "missing.jsonl: cannot read the tick log"),
    (["{log}", "-o", "{tmp}/r.txt"], "give an .html file"),
    (["{log}", "-o", "{tmp}/no/such/r.html"], "does not exist"),
    (["{log}", "--record", "{tmp}/nothing", "-o", "{tmp}/r.html"], "no such file or folder"),
])
def test_bad_report_input_is_one_line_exit_2(default_run, tmp_path, capsys, argv, message):
    argv = [a.format(tmp=tmp_path, log=default_run / "run.jsonl") for a in argv]
    assert main(["report", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and not (tmp_path / "r.html").exists()


@pytest.fixture(scope="module")
def browser():
    from tasks.report.browser import chromium, missing

    if missing():
        pytest.skip(missing())
    driver = chromium()
    yield driver
    driver.quit()


def _marks(driver) -> dict:
    return driver.execute_script(
        "const out = {}; for (const g of document.querySelectorAll('#tree .node')) {"
        " const m = g.querySelector('.mark'); if (m) out[g.dataset.name] = m.textContent; } return out;")


def test_the_report_in_a_real_browser(default_run, browser, tmp_path):
    from selenium.webdriver.common.by import By

    browser.get((default_run / "run.html").as_uri())
    errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert errors == []
    root = browser.execute_script("return document.querySelector('#tree .node').textContent")
    assert root.startswith(f"{SYMBOL}clean up")  # drawn as the admissible composite, not as a selector's {o}
    bars = browser.find_elements(By.CSS_SELECTOR, "#timeline .attempt")
    assert len(bars) == 4
    assert "failure" in bars[0].get_attribute("class") and bars[0].get_attribute("data-reason") == "not visible"
    assert "not visible" in bars[0].find_element(By.TAG_NAME, "title").get_attribute("textContent")
    soy = next(b for b in bars if b.get_attribute("data-subtask") == "soy_milk")
    success = int(soy.get_attribute("data-index"))
    slider = browser.find_element(By.ID, "slider")
    browser.execute_script("arguments[0].value = arguments[1]; arguments[0].dispatchEvent(new Event('input'))", slider, success - 1)
    before = _marks(browser)
    browser.execute_script("arguments[0].value = arguments[1]; arguments[0].dispatchEvent(new Event('input'))", slider, success)
    after = _marks(browser)
    assert before["cereal_bars"].startswith("{deferred: not visible") and before["rusk"] == "{waits for soy_milk}"
    assert after["soy_milk"] == "{done #1}" and "cereal_bars" not in after and after != before
    overview_before = browser.find_element(By.ID, "overview").get_attribute("src")
    soy.click()  # a click on the timeline jumps to the end of that attempt
    assert int(slider.get_attribute("value")) == success
    browser.execute_script("arguments[0].value = 0; arguments[0].dispatchEvent(new Event('input'))", slider)
    assert browser.find_element(By.ID, "overview").get_attribute("src") != overview_before  # the frames follow
    shot = tmp_path / "page.png"
    browser.save_screenshot(str(shot))
    from PIL import Image

    with Image.open(shot) as image:
        pixels = np.asarray(image.convert("RGB"), dtype=float)
    assert pixels.std() > 20 and len(np.unique(pixels.reshape(-1, 3)[::97], axis=0)) > 200  # not blank
    assert [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "ERROR")] == []
