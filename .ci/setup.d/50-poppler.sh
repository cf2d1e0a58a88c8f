# poppler's pdftoppm, for the test that renders the server's PDF figures (tests/server/test_figures.py), installed
# only when missing.
if ! command -v pdftoppm >/dev/null; then
	apt-get update -qq
	DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends poppler-utils >/dev/null
fi
# From here on a missing pdftoppm fails that test instead of skipping it.
export EVONAV_REQUIRE_PDFTOPPM=1
