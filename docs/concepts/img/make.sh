#!/usr/bin/env bash
# The figures of docs/concepts/synthesizer.md, made by the package itself. Run from the
# repository root: bash docs/concepts/img/make.sh (a few seconds; same bits every run).
set -euo pipefail
img=docs/concepts/img
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
gaitsynth run --controller tripod --steps 200 --out "$tmp/tripod" >/dev/null
gaitsynth run --controller tetrapod --steps 300 --out "$tmp/tetrapod" >/dev/null
gaitsynth train --seeds 1 --out "$tmp/train" >/dev/null
gaitsynth run --controller synth --model "$tmp/train/model.npz" --steps 400 --out "$tmp/synth" >/dev/null
cp "$tmp/tripod/gait.png" "$img/gait-tripod.png"
cp "$tmp/tripod/cm.png" "$img/cm-tripod.png"
cp "$tmp/tetrapod/gait.png" "$img/gait-tetrapod.png"
cp "$tmp/synth/gait.png" "$img/gait-synth.png"
cp "$tmp/synth/tip_x.png" "$img/tip-x-synth.png"
python "$img/labels.py"
