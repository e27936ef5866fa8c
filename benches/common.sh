# Sourced by the bench scripts from the repository root: BIN is
# $PHPUSH_BIN (a binary built elsewhere) or a fresh release build, and RES a
# scratch directory removed on exit.
if [ -n "${PHPUSH_BIN:-}" ]; then
  BIN=$PHPUSH_BIN
else
  timeout 900 cargo build --release --quiet || exit 1
  BIN=target/release/phpush
fi
RES=$(mktemp -d)
trap 'rm -rf "$RES"' EXIT
