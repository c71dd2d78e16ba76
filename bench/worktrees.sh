# shellcheck shell=bash
# Sourced by bench/resume_check.sh and bench/eval_check.sh from the repository root, with their
# commit arguments: checks that there are two or more, makes $work (removed on exit with every
# worktree in it) and defines `add_worktree REV`, which checks REV out into $work/wt_<sha> with
# this checkout's compiled extensions and sets $sha and $wt, or returns 1 for a commit already given.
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
}
