# benches/dds_lockstep.sh's CSV (target/bench-dds/lockstep.csv) as an SVG of two log-log panels:
# lockstep ticks per second and CPU time per module-tick against the number of
# modules, ours and the rclpy baselines, one and three swarm processes.
#   awk -f benches/plot_lockstep.awk target/bench-dds/lockstep.csv > lockstep.svg
BEGIN { FS = ","; W = 440; H = 300; L = 62; T = 34; PW = W - L - 34; PH = H - T - 46 }
NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
{
  n = $col["modules"]; p = $col["processes"]
  put("ours, " p " process" (p > 1 ? "es" : ""), n, $col["ours_ticks_per_s"], 1)
  put("rclpy, " p " process" (p > 1 ? "es" : ""), n, $col["rclpy_ticks_per_s"], 1)
  put("rclpy batched, " p " process" (p > 1 ? "es" : ""), n, $col["rclpy_batched_ticks_per_s"], 1)
  put("ours, " p " process" (p > 1 ? "es" : ""), n, $col["ours_cpu_us_per_module_tick"], 2)
}
function put(name, x, y, panel,   k) {
  if (y == "" || y == "-" || y + 0 <= 0) return
  k = panel SUBSEP name
  if (!(k in cnt)) { order[panel, ++names[panel]] = name }
  cnt[k]++; xs[k, cnt[k]] = log(x) / log(10); ys[k, cnt[k]] = log(y) / log(10)
  if (!(panel in ylo) || ys[k, cnt[k]] < ylo[panel]) ylo[panel] = ys[k, cnt[k]]
  if (!(panel in yhi) || ys[k, cnt[k]] > yhi[panel]) yhi[panel] = ys[k, cnt[k]]
  if (xlo == "" || xs[k, cnt[k]] < xlo) xlo = xs[k, cnt[k]]
  if (xhi == "" || xs[k, cnt[k]] > xhi) xhi = xs[k, cnt[k]]
}
function px(v, o) { return o + L + (v - X0) / (X1 - X0) * PW }
function py(v, panel) { return T + PH - (v - Y0[panel]) / (Y1[panel] - Y0[panel]) * PH }
function fmt(e) { v = 10 ^ e; return v >= 1000 ? sprintf("%d,%03d", int(v / 1000), v % 1000) : (v >= 1 ? sprintf("%d", v) : sprintf("%g", v)) }
END {
  split("#1f77b4 #d62728 #2ca02c #ff7f0e #9467bd #8c564b", color, " ")
  X0 = int(xlo); X1 = (xhi == int(xhi)) ? xhi : int(xhi) + 1
  printf "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" font-size=\"11\">\n", 2 * W, H
  printf "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n"
  split("lockstep ticks per second|CPU time per module-tick (µs, start-up included)", title, "|")
  for (panel = 1; panel <= 2; panel++) {
    o = (panel - 1) * W
    Y0[panel] = int(ylo[panel]) - (ylo[panel] < 0 ? 1 : 0); Y1[panel] = (yhi[panel] == int(yhi[panel])) ? yhi[panel] : int(yhi[panel]) + 1
    printf "<text x=\"%d\" y=\"20\" font-size=\"13\">%s</text>\n", o + L, title[panel]
    for (e = Y0[panel]; e <= Y1[panel]; e++) {
      printf "<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#e6e6e6\"/>\n", px(X0, o), px(X1, o), py(e, panel), py(e, panel)
      printf "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%s</text>\n", px(X0, o) - 4, py(e, panel) + 4, fmt(e)
    }
    for (e = X0; e <= X1; e++) {
      printf "<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#e6e6e6\"/>\n", px(e, o), px(e, o), py(Y0[panel], panel), py(Y1[panel], panel)
      printf "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n", px(e, o), py(Y0[panel], panel) + 16, fmt(e)
    }
    printf "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">modules</text>\n", px((X0 + X1) / 2, o), H - 8
    for (i = 1; i <= names[panel]; i++) {
      name = order[panel, i]; k = panel SUBSEP name
      c = name ~ /^ours/ ? color[1] : (name ~ /batched/ ? color[3] : color[2])
      dash = name ~ /3 processes/ ? " stroke-dasharray=\"5,3\"" : ""
      pts = ""
      for (j = 1; j <= cnt[k]; j++) pts = pts sprintf("%.1f,%.1f ", px(xs[k, j], o), py(ys[k, j], panel))
      printf "<polyline points=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"2\"%s/>\n", pts, c, dash
      printf "<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"2\"%s/>\n", px(X0, o) + 10, px(X0, o) + 28, py(Y0[panel], panel) - 14 * (names[panel] - i) - 10, py(Y0[panel], panel) - 14 * (names[panel] - i) - 10, c, dash
      printf "<text x=\"%.1f\" y=\"%.1f\">%s</text>\n", px(X0, o) + 32, py(Y0[panel], panel) - 14 * (names[panel] - i) - 6, name
    }
  }
  print "</svg>"
}
