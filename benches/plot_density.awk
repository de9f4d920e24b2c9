# benches/density.sh's CSV (target/bench-density/density.csv) as an SVG: a
# module-tick's CPU cost over the 9-module tunnel's against the number of
# modules (log scale), one line per build; the membrane as a lone point.
#   awk -f benches/plot_density.awk target/bench-density/density.csv > density.svg
BEGIN { FS = ","; W = 520; H = 320; L = 56; T = 30; PW = W - L - 150; PH = H - T - 46 }
NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
{
  b = $col["build"]; n = $col["modules"]; y = $col["ratio_to_tunnel"] + 0
  if (!(b in seen)) { seen[b] = 1; builds[++nb] = b }
  k = ++cnt[b]; xs[b, k] = log(n) / log(10); ys[b, k] = y; membrane[b, k] = (n != int(n ^ (1 / 3) + 0.5) ^ 3 && n != 9)
  if (y > ymax) ymax = y
  if (xlo == "" || xs[b, k] < xlo) xlo = xs[b, k]
  if (xs[b, k] > xhi) xhi = xs[b, k]
}
function px(v) { return L + (v - X0) / (X1 - X0) * PW }
function py(v) { return T + PH - v / Y1 * PH }
END {
  split("#1f77b4 #d62728 #2ca02c #ff7f0e", color, " ")
  X0 = int(xlo); X1 = (xhi == int(xhi)) ? xhi : int(xhi) + 1; Y1 = (ymax < 2.5) ? 2.5 : int(ymax) + 1
  printf "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" font-size=\"11\">\n", W, H
  printf "<rect width=\"%d\" height=\"%d\" fill=\"white\"/>\n", W, H
  printf "<text x=\"%d\" y=\"18\" font-size=\"13\">A module-tick's cost, x the 9-module tunnel's (CPU time, one run)</text>\n", L
  for (e = X0; e <= X1; e++) {
    printf "<line x1=\"%.1f\" y1=\"%d\" x2=\"%.1f\" y2=\"%d\" stroke=\"#ddd\"/>\n", px(e), T, px(e), T + PH
    printf "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">10^%d</text>\n", px(e), T + PH + 16, e
  }
  for (v = 0; v <= Y1; v += 0.5) {
    printf "<line x1=\"%d\" y1=\"%.1f\" x2=\"%d\" y2=\"%.1f\" stroke=\"%s\"/>\n", L, py(v), L + PW, py(v), (v == 2 ? "#999" : "#eee")
    printf "<text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%gx</text>\n", L - 6, py(v) + 4, v
  }
  printf "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">modules</text>\n", L + PW / 2, H - 8
  for (i = 1; i <= nb; i++) {
    b = builds[i]; path = ""
    for (k = 1; k <= cnt[b]; k++) {
      if (membrane[b, k]) {
        printf "<rect x=\"%.1f\" y=\"%.1f\" width=\"8\" height=\"8\" fill=\"none\" stroke=\"%s\" stroke-width=\"2\"/>\n", px(xs[b, k]) - 4, py(ys[b, k]) - 4, color[i]
        continue
      }
      path = path (path == "" ? "M" : "L") sprintf("%.1f,%.1f ", px(xs[b, k]), py(ys[b, k]))
      printf "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>\n", px(xs[b, k]), py(ys[b, k]), color[i]
    }
    printf "<path d=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"2\"/>\n", path, color[i]
    printf "<line x1=\"%d\" y1=\"%d\" x2=\"%d\" y2=\"%d\" stroke=\"%s\" stroke-width=\"2\"/>\n", L + PW + 14, T + 10 + 18 * i, L + PW + 34, T + 10 + 18 * i, color[i]
    printf "<text x=\"%d\" y=\"%d\">%s (blocks)</text>\n", L + PW + 40, T + 14 + 18 * i, b
  }
  printf "<rect x=\"%d\" y=\"%d\" width=\"8\" height=\"8\" fill=\"none\" stroke=\"#555\" stroke-width=\"2\"/>\n", L + PW + 20, T + 18 * (nb + 1) + 6
  printf "<text x=\"%d\" y=\"%d\">membrane, 10,082</text>\n", L + PW + 40, T + 18 * (nb + 1) + 14
  print "</svg>"
}
