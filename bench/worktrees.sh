# shellcheck shell=bash
# Sourced by bench/resume_check.sh and bench/eval_check.sh from the repository root, with their
# commit arguments: checks that there are two or more, makes $work (removed on exit with every
# worktree in it) and defines `add_worktree REV`, which checks REV out into $work/wt_<sha> with
# this checkout's compiled extensions (its own _fastll build where its _fastll.c differs) and sets
# $sha and $wt, or returns 1 for a commit already given.
(( $# >= 2 )) || { echo "usage: bash $0 REV REV [REV ...] (the first is the reference)"; exit 2; }
work=$(mktemp -d)
cleanup() { for w in "$work"/wt_*; do [ -d "$w" ] && git worktree remove --force "$w"; done; rm -rf "$work"; }
trap cleanup EXIT
add_worktree() {
  sha=$(git rev-parse --short "$1"); wt=$work/wt_$sha
  [ -e "$wt.done" ] && { echo "$1 is $sha, given already: skipped"; return 1; }
  touch "$wt.done"
  git worktree add -q --detach "$wt" "$sha"
  cp tsl_rl/control/*.so "$wt/tsl_rl/control/"
  # a commit whose C low level differs from this checkout's gets its own build (its structs may
  # differ from this checkout's library); the C++ one needs pinocchio's build environment, so a
  # difference there is only reported
  if ! cmp -s tsl_rl/control/_fastll.c "$wt/tsl_rl/control/_fastll.c"; then
    local root; root=$(pwd)
    (cd "$wt" && TSL_RL_EXTENSIONS=_fastll python "$root/setup.py" -q build_ext --inplace > "$wt.build.log" 2>&1) \
      || { echo "$1: building its _fastll.c failed, see $wt.build.log"; exit 1; }
    echo "$1 ($sha): its own _fastll built (the C source differs from this checkout's)"
  fi
  if ! cmp -s tsl_rl/control/_fasttsid.cpp "$wt/tsl_rl/control/_fasttsid.cpp"; then
    echo "$1 ($sha): its _fasttsid.cpp differs from this checkout's; it runs this checkout's build" >&2
  fi
}
