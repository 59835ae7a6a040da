# gnuplot -e "data='bench/results/work_precision.tsv'; out='docs/work-precision.png'" bench/work_precision.gp
set terminal pngcairo size 1200,900 font "Sans,10"
set output out
set datafile separator "\t"
set logscale xy
set format x "10^{%L}"
set format y "10^{%L}"
set xlabel "run time [s]"
set ylabel "relative end-state error"
set grid
set key bottom left
set multiplot layout 2,2 title "plantkit work-precision: rtol 1e-4 ... 1e-12 (atol = rtol/100)"
cases = "cart_near_upright cart_swing motor_step arm_swing"
titles = "'cart pendulum, theta0 = 0.1, 10 s' 'cart pendulum, theta0 = pi - 0.5, 10 s' 'DC motor, 1 V step, 5 s' 'manipulator, theta0 = pi - 0.5, 10 s'"
do for [i=1:4] {
  c = word(cases, i)
  set title word(titles, i)
  plot for [m in "bdf adams dopri5"] data using (strcol(1) eq c && strcol(2) eq m ? $5 : NaN):4 with linespoints title m
}
unset multiplot
