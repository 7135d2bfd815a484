#!/usr/bin/env bash
# `uwbfuse COMMAND --help` (and -h) for every command, on the real binary: status 0, the command's
# own usage line and its options, none of another command's, and the pointer to the full list.
# An unknown command gets the whole usage on stderr and status 2.
set -uo pipefail
bin=$1
fail=0
bad() { echo "FAIL $*"; fail=1; }

# command, an option only its help shows
cases=(
  "serve|--listen 127.0.0.1:8080"
  "simulate|--scenario"
  "replay|--smooth"
  "calibrate-imu|--init-static"
  "allan|--taus octave|decade|all"
  "token|--role read|admin"
  "export-recording|--run ID"
  "survey|--height ID=Z"
  "calibrate-delays|--stops"
  "ports|list serial ports"
  "version|print the version"
)
for c in "${cases[@]}"; do
  cmd=${c%%|*}
  want=${c#*|}
  for flag in --help -h; do
    out=$("$bin" "$cmd" "$flag" 2>/dev/null)
    status=$?
    [ "$status" -eq 0 ] || bad "$cmd $flag: status $status"
    [ "$(printf '%s\n' "$out" | head -1)" = "usage: uwbfuse $cmd [OPTIONS]" ] ||
      bad "$cmd $flag: first line is '$(printf '%s\n' "$out" | head -1)'"
    printf '%s\n' "$out" | grep -qF -- "$want" || bad "$cmd $flag: '$want' not shown"
    printf '%s\n' "$out" | grep -qF 'uwbfuse --help' || bad "$cmd $flag: no pointer to 'uwbfuse --help'"
    # Only this command's part: no other command's line.
    for other in "${cases[@]}"; do
      o=${other%%|*}
      [ "$o" = "$cmd" ] && continue
      printf '%s\n' "$out" | grep -qE "^  $o( |$)" && bad "$cmd $flag: shows the '$o' command too"
    done
  done
done
# --help after other arguments, and on a subcommand of token.
"$bin" token create --role admin --help | grep -qF -- '--role read|admin' || bad "token create --help"
"$bin" replay --in nowhere.jsonl --help >/dev/null || bad "replay --in X --help: nonzero status"

"$bin" no-such-command >/dev/null 2>"${TMPDIR:-/tmp}/cli_help.$$"
status=$?
[ "$status" -eq 2 ] || bad "unknown command: status $status"
grep -q "unknown command 'no-such-command'" "${TMPDIR:-/tmp}/cli_help.$$" || bad "unknown command: not named"
grep -q "^  calibrate-delays" "${TMPDIR:-/tmp}/cli_help.$$" || bad "unknown command: the whole usage not shown"
rm -f "${TMPDIR:-/tmp}/cli_help.$$"

[ "$fail" -eq 0 ] && echo "cli help: every command's --help checked"
exit "$fail"
