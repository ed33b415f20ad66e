"""Headless Chromium for the report page: Debian's ``chromium`` driven by Selenium through ``chromium-driver``.

Playwright's own browser download cannot work offline; Selenium with the system's packaged Chromium and
driver does (``apt-get install chromium chromium-driver``, ``pip install selenium``).
"""

from __future__ import annotations

import shutil
import typing


def missing() -> str:
    """Why a headless Chromium cannot be driven here, or ``""`` when it can."""
    lacking = [pkg for pkg, program in (("chromium", "chromium"), ("chromium-driver", "chromedriver")) if not shutil.which(program)]
    if lacking:
        return f"needs Debian's {' and '.join(lacking)} (apt-get install {' '.join(lacking)})"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "needs selenium (pip install selenium)"
    return ""


def chromium(width: int = 1400, height: int = 1600) -> typing.Any:
    """A headless Chromium WebDriver that keeps the page's console log (``driver.get_log("browser")``)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", f"--window-size={width},{height}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
