#!/usr/bin/env bash
# Set everything up in .venv, build the docs site with warnings as errors (mkdocs build --strict, ~20 s),
# and run the default test suite (long studies are marked benchmark; the tutorial notebook runs by nbmake).
set -euo pipefail
cd "$(dirname "$0")"
bash ./setup.sh
NO_MKDOCS_2_WARNING=1 .venv/bin/mkdocs build --strict --quiet --site-dir "${MDEP_SITE_DIR:-site}"
echo "docs site built: ${MDEP_SITE_DIR:-site}/index.html"
.venv/bin/python -m pytest -q -p no:cacheprovider "$@"
