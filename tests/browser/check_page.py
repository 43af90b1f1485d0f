#!/usr/bin/env python3
"""Opens a gaitsweep page in headless Chromium (Selenium and chromedriver) and checks it.

  check_page.py report URL --shots DIR [--expect-absent NAME ...]
  check_page.py dashboard URL --shots DIR [--progress-change SECONDS] [--min-charts N]

Every page: no console error, every chart element holds at least one data mark (a path,
rect or circle of a Vega mark that is not an axis, legend or frame), no injected markup ran
(window.gsPwned stays undefined; tests put '<img onerror>' and '</script>' into the data).
A report: every chart of its JSON is drawn; the named sections say their data are absent.
A dashboard: the progress number changes within SECONDS while the sweep runs.
Screenshots go to DIR. Exit 0 pass, 1 fail, 77 when Selenium, Chromium or chromedriver is
missing.
"""
import argparse
import os
import shutil
import sys
import time

try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
except ImportError:
    print("SKIP: python3-selenium is not installed")
    sys.exit(77)

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver") or ("/usr/bin/chromedriver" if os.path.exists("/usr/bin/chromedriver") else None)

# Data marks of every chart: children of Vega's mark groups other than group marks (whose
# children are frames), with a non-empty geometry.
MARKS_JS = """
const out = [];
document.querySelectorAll('.chart').forEach(function (el) {
  const marks = el.querySelectorAll('g.role-mark:not(.mark-group) > path, g.role-mark:not(.mark-group) > rect, ' +
                                    'g.role-mark:not(.mark-group) > circle, g.role-mark:not(.mark-group) > line');
  let drawn = 0;
  marks.forEach(function (m) {
    const d = m.getAttribute('d');
    if (m.tagName !== 'path' || (d && d.length > 2)) drawn += 1;
  });
  let canvas = 0;
  el.querySelectorAll('canvas').forEach(function (c) {
    const data = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    for (let i = 3; i < data.length; i += 4) if (data[i] !== 0) { canvas += 1; break; }
  });
  out.push([el.dataset.chart, drawn, canvas]);
});
return out;
"""


def browser():
    if not CHROMIUM or not DRIVER:
        print("SKIP: chromium or chromedriver is not installed")
        sys.exit(77)
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1400,1000", "--hide-scrollbars"):
        options.add_argument(a)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(DRIVER), options=options)


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def wait_for(driver, script, seconds, what):
    end = time.time() + seconds
    while time.time() < end:
        v = driver.execute_script(script)
        if v:
            return v
        time.sleep(0.2)
    fail("timed out after %d s waiting for %s" % (seconds, what))


def console_errors(driver):
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


def check_marks(driver, min_charts):
    charts = driver.execute_script(MARKS_JS)
    if len(charts) < min_charts:
        fail("%d chart elements, expected at least %d" % (len(charts), min_charts))
    empty = [c[0] for c in charts if c[1] == 0 and c[2] == 0]
    if empty:
        fail("charts without a data mark: " + ", ".join(empty))
    print("charts with data marks: %d (%s)" % (len(charts), ", ".join("%s:%d" % (c[0], c[1]) for c in charts)))
    return charts


def full_screenshot(driver, path):
    height = driver.execute_script("return document.documentElement.scrollHeight")
    driver.set_window_size(1400, min(max(height, 800), 16000))
    driver.save_screenshot(path)
    driver.set_window_size(1400, 1000)
    print("screenshot: " + path)


def check_report(driver, args):
    driver.get(args.url)
    n = wait_for(driver, "return document.body.dataset.rendered || document.body.dataset.error", 60, "the report")
    err = driver.execute_script("return document.body.dataset.error")
    if err:
        fail("the report page reported: " + err)
    expected = driver.execute_script(
        "return JSON.parse(document.getElementById('gs-report').textContent).sections"
        ".reduce(function (n, s) { return n + (s.present ? s.charts.length : 0); }, 0)")
    charts = check_marks(driver, expected)
    if len(charts) != expected or int(n) != expected:
        fail("%d charts drawn, the report holds %d" % (len(charts), expected))
    for name in args.expect_absent:
        text = driver.execute_script(
            "const s = document.getElementById('section-' + arguments[0]);"
            "const p = s && s.querySelector('p.absent'); return p ? p.textContent : null;", name)
        if not text:
            fail("section %s does not say that its data are absent" % name)
        print("absent section %s says: %s" % (name, text))
    full_screenshot(driver, os.path.join(args.shots, "report.png"))


def check_dashboard(driver, args):
    driver.get(args.url)
    wait_for(driver, "return Number(document.body.dataset.refreshed || 0) >= 1", 30, "the first refresh")
    first = driver.execute_script("return document.getElementById('progress').textContent")
    print("progress at first: " + first)
    driver.save_screenshot(os.path.join(args.shots, "dashboard_start.png"))
    if args.progress_change > 0:
        end = time.time() + args.progress_change
        now = first
        while time.time() < end and now == first:
            time.sleep(0.3)
            now = driver.execute_script("return document.getElementById('progress').textContent")
        if now == first:
            fail("the progress number stayed %r for %d s" % (first, args.progress_change))
        print("progress changed to: " + now)
    if args.wait_finished > 0:
        wait_for(driver, "return document.getElementById('eta').textContent === 'done'", args.wait_finished,
                 "the sweep to finish")
        refreshed = int(driver.execute_script("return document.body.dataset.refreshed"))
        wait_for(driver, "return Number(document.body.dataset.refreshed) > %d" % refreshed, 30, "one more refresh")
    check_marks(driver, args.min_charts)
    full_screenshot(driver, os.path.join(args.shots, "dashboard.png"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("kind", choices=["report", "dashboard"])
    ap.add_argument("url")
    ap.add_argument("--shots", required=True)
    ap.add_argument("--expect-absent", nargs="*", default=[])
    ap.add_argument("--expect-text", nargs="*", default=[], help="SELECTOR=TEXT the element must contain")
    ap.add_argument("--progress-change", type=float, default=0.0)
    ap.add_argument("--wait-finished", type=float, default=0.0)
    ap.add_argument("--min-charts", type=int, default=1)
    args = ap.parse_args()
    os.makedirs(args.shots, exist_ok=True)
    driver = browser()
    try:
        (check_report if args.kind == "report" else check_dashboard)(driver, args)
        for selector in args.expect_text:
            sel, _, text = selector.partition("=")
            got = driver.execute_script(
                "const e = document.querySelector(arguments[0]); return e ? e.textContent : null;", sel)
            if got is None or text not in got:
                fail("%s does not show %r as text (it shows %r)" % (sel, text, got and got[:300]))
            print("%s shows %r as text" % (sel, text))
        if driver.execute_script("return window.gsPwned !== undefined"):
            fail("markup from the data ran as code")
        errors = console_errors(driver)
        if errors:
            fail("console errors: " + "; ".join(e.get("message", "") for e in errors))
        print("no console errors; no injected code ran")
    finally:
        driver.quit()
    print("PASS")


if __name__ == "__main__":
    main()
