#include "monitor/flow_plot.h"

#include <algorithm>
#include <cmath>

#include "monitor/svg.h"

namespace flotilla::monitor {

std::string FlowQuiverSvg(const std::string& title, const world::FlowField& f, double R) {
  const double size = 600, margin = 40;
  const double scale = (size - 2 * margin) / (2 * f.half_extent());  // px per metre
  auto px = [&](double x) { return margin + (x + f.half_extent()) * scale; };
  auto py = [&](double y) { return margin + (f.half_extent() - y) * scale; };
  const int every = std::max(1, f.cells() / 30);
  double vmax = 0;
  for (int j = 0; j < f.cells(); ++j) {
    for (int i = 0; i < f.cells(); ++i) vmax = std::max(vmax, std::hypot(f.cell(i, j).x, f.cell(i, j).y));
  }
  // The fastest arrow spans 1.8 of the drawn cells.
  const double arrow = vmax > 0 ? 1.8 * every * f.cell_size() * scale / vmax : 0;
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + SvgNum(size) + "\" height=\"" +
                  SvgNum(size + 30) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"" + SvgNum(size / 2) + "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" + SvgEscape(title) +
       "</text>\n";
  s += "<circle cx=\"" + SvgNum(px(0)) + "\" cy=\"" + SvgNum(py(0)) + "\" r=\"" + SvgNum(R * scale) +
       "\" fill=\"none\" stroke=\"#444\" stroke-width=\"2\"/>\n";
  for (int j = every / 2; j < f.cells(); j += every) {
    for (int i = every / 2; i < f.cells(); i += every) {
      const world::Vec2 c = f.CellCentre(i, j);
      const world::Vec2 v = f.cell(i, j);
      const double speed = std::hypot(v.x, v.y);
      if (speed <= 0) continue;
      const double x0 = px(c.x), y0 = py(c.y);
      const double x1 = x0 + v.x * arrow, y1 = y0 - v.y * arrow;
      const double q = speed / vmax;
      char colour[16];
      std::snprintf(colour, sizeof colour, "#%02x30%02x", static_cast<int>(255 * q), static_cast<int>(255 * (1 - q)));
      // The shaft and a small head.
      const double hx = (x1 - x0), hy = (y1 - y0), hl = std::hypot(hx, hy);
      s += "<line x1=\"" + SvgNum(x0) + "\" y1=\"" + SvgNum(y0) + "\" x2=\"" + SvgNum(x1) + "\" y2=\"" + SvgNum(y1) +
           "\" stroke=\"" + colour + "\" stroke-width=\"1.2\"/>\n";
      if (hl > 3) {
        const double ux = hx / hl, uy = hy / hl, h = std::min(4.0, hl / 2);
        s += "<path d=\"M" + SvgNum(x1) + "," + SvgNum(y1) + " L" + SvgNum(x1 - h * ux + h * 0.5 * uy) + "," +
             SvgNum(y1 - h * uy - h * 0.5 * ux) + " L" + SvgNum(x1 - h * ux - h * 0.5 * uy) + "," +
             SvgNum(y1 - h * uy + h * 0.5 * ux) + " Z\" fill=\"" + colour + "\"/>\n";
      }
    }
  }
  char legend[96];
  std::snprintf(legend, sizeof legend, "fastest %.3f m/s (red), mean %.3f m/s; wall radius %.2f m", vmax,
                f.MeanSpeed(R), R);
  s += "<text x=\"" + SvgNum(size / 2) + "\" y=\"" + SvgNum(size + 18) + "\" text-anchor=\"middle\">" + legend +
       "</text>\n</svg>\n";
  return s;
}

}  // namespace flotilla::monitor
