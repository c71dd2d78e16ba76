# Sourced by snapshot_run.sh, restore_run.sh and digit_ppo/resume.sh (from the repository root):
# checkpoint_dir_of SNAPSHOT prints where SNAPSHOT's full checkpoint lives. A snapshot under
# results/ (results/<x>, ./results/<x>/ or its absolute path) keeps it in snapshots/<x>; any other
# folder keeps it in itself.
checkpoint_dir_of() {
  local rel
  rel=$(realpath -m --relative-to=. "$1")
  case $rel in
    results/*) echo "snapshots/${rel#results/}" ;;
    *) echo "$1" ;;
  esac
}
