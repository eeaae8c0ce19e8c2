#!/usr/bin/env bash
# Carries unfinished runs from one machine to the next through the repository. A run's replay
# buffer lives only in its checkpoints, and a machine here may not outlive the sitting, so a
# long run (#19's 2M-step hardcore SAC runs take ≈ 6.7 h) is packed into carry/ before a stop
# and unpacked on the next machine, where `--resume` goes on from the same step. Resuming with a
# binary built from the same tag continues the run exactly (tests/command/end_to_end.sh; across
# machines: docs/data/using_skills/README.md).
#
#   scripts/run-carry.sh pack RUNS_DIR NAME...  carry/NAME.tar.xz.NN: the run's config, metrics,
#                                               latest checkpoint and RUNS_DIR/NAME.log, xz-
#                                               compressed (a hardcore fine-tuning run at 60k steps:
#                                               13 MB, ≈ 9 MB of it networks and Adam moments),
#                                               in parts below 45 MB; replaces an older pack of NAME
#   scripts/run-carry.sh unpack RUNS_DIR        restores each carried run whose RUNS_DIR/NAME is
#                                               absent (a run already here is newer; it stays)
#   scripts/run-carry.sh drop NAME...           removes NAME's pack (the run has finished)
# ROEL_CARRY_DIR: where packs go (default carry/ of this checkout).
# The checkpoint's manifest (SHA-256 of each file) is checked again by `--resume` before anything
# changes, so a damaged pack stops the run with an error instead of training on bad state.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
carry=${ROEL_CARRY_DIR:-$here/carry}  # another folder only for the tests
usage="usage: run-carry.sh pack RUNS_DIR NAME... | unpack RUNS_DIR | drop NAME..."
die() { echo "run-carry: $*" >&2; exit 2; }
[[ $# -ge 1 ]] || die "$usage"
verb=$1; shift
case $verb in
  pack)
    [[ $# -ge 2 ]] || die "$usage"
    runs=$1; shift
    mkdir -p "$carry"
    for name in "$@"; do
      dir="$runs/$name"
      [[ -f "$dir/config.json" ]] || die "$dir: not a run directory (no config.json)"
      [[ -f "$dir/checkpoints/latest" ]] || die "$dir/checkpoints/latest: missing (no checkpoint to carry)"
      # Built aside and moved into place, so a stop mid-pack leaves the previous pack whole. A
      # live run may replace and prune its checkpoint meanwhile: the latest one is linked aside
      # first (its files are never rewritten) and the metrics copied after it, which a resume
      # truncates back to the checkpoint.
      tmp=$(mktemp -d "$carry/.pack.XXXXXX")
      stage="$tmp/stage/$name"
      for try in 1 2 3; do
        latest=$(<"$dir/checkpoints/latest")
        rm -rf "$stage" && mkdir -p "$stage/checkpoints"
        cp -al "$dir/checkpoints/$latest" "$stage/checkpoints/" 2>/dev/null ||
          cp -a "$dir/checkpoints/$latest" "$stage/checkpoints/" 2>/dev/null || continue
        [[ -f "$stage/checkpoints/$latest/manifest.json" ]] && break
      done
      [[ $latest =~ ^iteration_[0-9]+$ && -f "$stage/checkpoints/$latest/manifest.json" ]] ||
        { rm -rf "$tmp"; die "$dir/checkpoints/latest: '$latest' is not a complete checkpoint"; }
      echo "$latest" >"$stage/checkpoints/latest"
      for f in config.json metrics.jsonl curve.csv; do if [[ -f "$dir/$f" ]]; then cp "$dir/$f" "$stage/"; fi; done
      if [[ -f "$runs/$name.log" ]]; then cp "$runs/$name.log" "$tmp/stage/"; fi
      (cd "$tmp/stage" && tar -cf - *) | xz -9 -T1 --lzma2=preset=9,dict=192MiB |
        split -b 45M -d -a 2 - "$tmp/$name.tar.xz."
      rm -f "$carry/$name.tar.xz."*
      mv "$tmp/$name.tar.xz."* "$carry/" && rm -rf "$tmp"
      echo "run-carry: packed $name ($latest) into $(ls "$carry/$name.tar.xz."* | wc -l) part(s), $(du -ch "$carry/$name.tar.xz."* | tail -1 | cut -f1)"
    done
    ;;
  unpack)
    [[ $# -eq 1 ]] || die "$usage"
    runs=$1
    mkdir -p "$runs"
    shopt -s nullglob
    for first in "$carry"/*.tar.xz.00; do
      name=$(basename "$first" .tar.xz.00)
      if [[ -e "$runs/$name" ]]; then echo "run-carry: $runs/$name exists; its carried pack is not unpacked"; continue; fi
      tmp=$(mktemp -d "$runs/.unpack.XXXXXX")
      cat "$carry/$name.tar.xz."* | xz -d 2>/dev/null | tar -C "$tmp" -xf - 2>/dev/null ||
        { rm -rf "$tmp"; die "$carry/$name.tar.xz.*: damaged pack (xz or tar failed)"; }
      [[ -f "$tmp/$name/config.json" ]] || { rm -rf "$tmp"; die "$carry/$name.tar.xz.*: holds no $name/config.json"; }
      if [[ -f "$tmp/$name.log" ]]; then mv "$tmp/$name.log" "$runs/$name.log"; fi
      mv "$tmp/$name" "$runs/$name" && rmdir "$tmp"
      echo "run-carry: unpacked $name at $(<"$runs/$name/checkpoints/latest")"
    done
    ;;
  drop)
    [[ $# -ge 1 ]] || die "$usage"
    for name in "$@"; do rm -f "$carry/$name.tar.xz."*; done
    ;;
  *) die "$usage" ;;
esac
