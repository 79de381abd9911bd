# bench/plot.gp -- MSE (log) against time ratio, one curve per method, from
# the data paper_bench writes. Usage (make bench does this):
#   gnuplot -e "panels='DIR/plot.gp'; outfile='docs/quality_speed.png'" bench/plot.gp
# `panels` (written by paper_bench) names one data file per panel; each file
# holds blocks "title" / ratio MSE samples%, in a fixed order: 12 wavelet
# curves (Haar, D4, BL33 x full, footprint x skip, no skip), the two
# baselines, then (neghip only) the paper's three curves.

load panels
n = words(panel_files)
floor = 1e-4   # MSE 0 (identical image) is drawn at this floor of the log axis
clampm(m) = (m < floor ? floor : m)

set terminal pngcairo size (520 * n + 330), 560 font ",10"
set output outfile

# Colours per wavelet; solid = rule full, dashed = footprint; filled points =
# with empty-space skipping, open = without.
set style line 1  lc rgb "#d62728" dt 1 pt 7 ps 0.9 lw 1.5
set style line 2  lc rgb "#d62728" dt 1 pt 6 ps 0.9 lw 1
set style line 3  lc rgb "#ff9896" dt 2 pt 5 ps 0.8 lw 1.5
set style line 4  lc rgb "#ff9896" dt 2 pt 4 ps 0.8 lw 1
set style line 5  lc rgb "#1f77b4" dt 1 pt 7 ps 0.9 lw 1.5
set style line 6  lc rgb "#1f77b4" dt 1 pt 6 ps 0.9 lw 1
set style line 7  lc rgb "#17becf" dt 2 pt 5 ps 0.8 lw 1.5
set style line 8  lc rgb "#17becf" dt 2 pt 4 ps 0.8 lw 1
set style line 9  lc rgb "#2ca02c" dt 1 pt 7 ps 0.9 lw 1.5
set style line 10 lc rgb "#2ca02c" dt 1 pt 6 ps 0.9 lw 1
set style line 11 lc rgb "#98df8a" dt 2 pt 5 ps 0.8 lw 1.5
set style line 12 lc rgb "#98df8a" dt 2 pt 4 ps 0.8 lw 1
set style line 13 lc rgb "#000000" dt 3 pt 1 ps 0.8 lw 2
set style line 14 lc rgb "#7f7f7f" dt 3 pt 2 ps 0.8 lw 2
set style line 15 lc rgb "#d62728" dt 4 pt 9 ps 1.6 lw 1
set style line 16 lc rgb "#1f77b4" dt 4 pt 9 ps 1.6 lw 1
set style line 17 lc rgb "#2ca02c" dt 4 pt 9 ps 1.6 lw 1

set multiplot layout 1, n + 1 title "MSE against the uniform reference vs time ratio (wavecast paper\\_bench; MSE 0 drawn at 1e-4)"
set logscale y
set format y "10^{%L}"
set yrange [floor / 2 : 1000]
set xrange [0 : *]
set grid
set xlabel "time / reference time (same run)"
set ylabel "MSE (0..255, RGB)"
unset key
do for [p = 1 : n] {
    f = word(panel_files, p)
    t = word(panel_titles, p)
    set title t noenhanced
    nb = int(word(panel_blocks, p))
    plot for [i = 0 : nb - 1] f index i using 1:(clampm($2)) with linespoints ls (i + 1) title columnheader(1)
}
# The key, in a panel of its own, from the first file (which has every curve).
f = word(panel_files, 1)
nb = int(word(panel_blocks, 1))
unset title
unset border
unset tics
unset xlabel
unset ylabel
unset grid
set key inside left center noenhanced spacing 1.1
set yrange [1 : 2]
set xrange [0 : 1]
plot for [i = 0 : nb - 1] f index i using (-1):(-1) with linespoints ls (i + 1) title columnheader(1)
unset multiplot
