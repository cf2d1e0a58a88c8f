# Debian's Chromium for the dashboard's browser tests (tests/web), installed only when missing. Playwright
# drives it through executable_path; `playwright install` (which downloads a browser build) is never run.
if [ ! -x /usr/bin/chromium ]; then
	apt-get update
	DEBIAN_FRONTEND=noninteractive apt-get install -y chromium
fi
# From here on a missing browser fails the browser tests instead of skipping them.
export EVONAV_REQUIRE_BROWSER=1
