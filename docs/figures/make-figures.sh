#!/usr/bin/env bash
# Regenerates the figures of docs/model.md from the library (make docs-figures).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
out="$top/docs/figures"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cc -std=c11 -O2 -I"$top/lib/include" -I"$top/firmware/params" "$out/figdata.c" "$top/build/lib/libsparky.a" -o "$tmp/figdata"
"$tmp/figdata" accel-vs-torque 2.2 -0.4 > "$tmp/avt.dat"
"$tmp/figdata" wellposed > "$tmp/wp.dat"
gnuplot <<GP
set terminal pngcairo size 900,560 font ",11"
set output "$tmp/accel-vs-torque.png"
set title "Default Sparky, theta = 2.2 rad, phi = -0.4 rad: acceleration against motor torque"
set xlabel "motor torque T (N m)"
set ylabel "acceleration a (m/s^2)"
set grid
set key top left
plot "$tmp/avt.dat" using 1:2 with lines dt 3 lc 1 title "push (all T)", \
     "" using 1:(\$2*\$3) with lines lw 3 lc 1 title "push, feasible", \
     "" using 1:4 with lines dt 3 lc 2 title "lift-push (all T)", \
     "" using 1:(\$4*\$5) with lines lw 3 lc 2 title "lift-push, feasible", \
     "" using 1:6 with lines dt 3 lc 3 title "lift-pull, backward (all T)", \
     "" using 1:(\$6*\$7) with lines lw 3 lc 3 title "lift-pull, feasible"
set output "$tmp/wellposed.png"
set title "Moving backward: normalised coefficient of a (well-posed where > 0), phi = 0"
set xlabel "link angle theta (rad)"
set ylabel "object-floor friction mu3"
set cblabel "D / (l2 sin(theta) M_total) - 0.001" noenhanced
set view map
set xrange [0.02:3.1]
set yrange [0:2]
set palette defined (-1 "red", 0 "white", 1 "blue")
set cbrange [-1:1]
unset key
splot "$tmp/wp.dat" using 1:2:3 with pm3d, "" using 1:2:(0) with lines lc black nosurface
GP
mv "$tmp/accel-vs-torque.png" "$tmp/wellposed.png" "$out/"
echo "wrote $out/accel-vs-torque.png $out/wellposed.png"
