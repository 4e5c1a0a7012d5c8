# glint experiment drift: Fig. 9 of the paper as glint measures it (robot paper-54).
# Run in this directory: gnuplot drift.gp
set datafile missing '?'
set key bottom right
set grid
set xlabel 'time from cold (s)'
set ylabel 'period P (samples per wheel turn)'
set xrange [0:180]
do for [fmt in 'png svg'] {
  if (fmt eq 'png') { set terminal pngcairo size 1000,700 font ',10'; set output 'drift.png' }
  if (fmt eq 'svg') { set terminal svg size 1000,700 font ',10'; set output 'drift.svg' }
  set multiplot layout 2,1 title 'Robot paper-54: detected period P per 5 s, target 129'
  set title 'open loop (fixed PWM = the calibrated duties)'
  plot 'drift.dat' index 0 using 1:2 with linespoints title 'left', '' index 0 using 1:3 with linespoints title 'right', '' index 0 using 1:6 with lines dt 2 title 'left (true)', '' index 0 using 1:7 with lines dt 2 title 'right (true)'
  set title 'auto-corrected (controller: a long move at the same speed)'
  plot 'drift.dat' index 0 using 1:4 with linespoints title 'left', '' index 0 using 1:5 with linespoints title 'right', '' index 0 using 1:8 with lines dt 2 title 'left (true)', '' index 0 using 1:9 with lines dt 2 title 'right (true)'
  unset multiplot
  set output
}
