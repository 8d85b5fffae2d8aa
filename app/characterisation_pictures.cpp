#include "app/characterisation_pictures.hpp"

#include "common/atomic_file.hpp"
#include "common/format.hpp"
#include "common/plot.hpp"
#include "fem/field_output.hpp"
#include "mesh/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace diaphragm::app {

namespace {

ShapeSnapshot snapshot(const fem::AxisymmetricSolid& solid, const fem::Vector& x,
                       const std::vector<mesh::RigidPart>& parts, double x_mm, double p_MPa,
                       const std::vector<fem::PointStress>& ns) {
  ShapeSnapshot s;
  s.x_mm = x_mm, s.p_MPa = p_MPa;
  const auto& m = solid.mesh();
  const std::vector<Eigen::Vector2d> p = solid.deformed_nodes(x);
  // Each 6-node triangle as its four linear sub-triangles, through the deformed mid-side nodes.
  static constexpr int sub[4][3] = {{0, 3, 5}, {3, 1, 4}, {5, 4, 2}, {3, 4, 5}};
  auto add = [&](int a, int b, int c) {
    s.triangles.push_back({p[a].x(), p[a].y(), p[b].x(), p[b].y(), p[c].x(), p[c].y()});
    s.nodes.push_back({a, b, c});
    s.von_mises.push_back((ns[a].von_mises + ns[b].von_mises + ns[c].von_mises) / 3.0);
  };
  for (const auto& t : m.triangles)
    for (const auto& k : sub) add(t[k[0]], t[k[1]], t[k[2]]);
  // Each 9-node quadrilateral as its four sub-quadrilaterals of the 3 x 3 nodes, two triangles each.
  static constexpr int grid[3][3] = {{0, 4, 1}, {7, 8, 5}, {3, 6, 2}};  // [row][column] -> local node
  for (const auto& q : m.quads)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        const int a = q[grid[j][i]], b = q[grid[j][i + 1]], c = q[grid[j + 1][i + 1]], d = q[grid[j + 1][i]];
        add(a, b, c);
        add(a, c, d);
      }
  for (const auto& part : parts) {
    const double dz = part.moves_with_shaft ? x_mm : 0.0;
    std::vector<std::pair<double, double>> line;
    for (const auto& e : part.surface)
      for (const auto& q : mesh::polygonize(e, 0.01)) line.push_back({q.x(), q.y() + dz});
    s.rigid.push_back(std::move(line));
  }
  return s;
}

// Polylines (one VTK poly-line cell each, a part_id cell array naming them in order) as a small ascii VTU.
std::string polylines_vtu(const std::vector<std::vector<Eigen::Vector2d>>& lines, const std::vector<std::string>& names) {
  std::size_t np = 0;
  for (const auto& l : lines) np += l.size();
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<!-- diaphragm rigid parts (r, z, 0) in mm; part_id:";
  for (std::size_t i = 0; i < names.size(); ++i) o << " " << i << ":" << names[i];
  o << " -->\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n"
    << "<Piece NumberOfPoints=\"" << np << "\" NumberOfCells=\"" << lines.size() << "\">\n<CellData>\n"
    << "<DataArray type=\"Int32\" Name=\"part_id\" format=\"ascii\">";
  for (std::size_t i = 0; i < lines.size(); ++i) o << " " << i;
  o << "</DataArray>\n</CellData>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& l : lines)
    for (const auto& p : l) o << format("%.9g %.9g 0\n", p.x(), p.y());
  o << "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">";
  for (std::size_t k = 0; k < np; ++k) o << " " << k;
  o << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">";
  std::size_t off = 0;
  for (const auto& l : lines) o << " " << (off += l.size());
  o << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">";
  for (std::size_t i = 0; i < lines.size(); ++i) o << " 4";
  o << "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  return o.str();
}

plot::Series fit_series(const calib::LinearFit& f, const std::string& label) {
  plot::Series l;
  l.label = label;
  l.x = {f.x_lo, f.x_hi};
  l.y = {f.slope * f.x_lo + f.intercept, f.slope * f.x_hi + f.intercept};
  l.dash = plot::Dash::dashed;
  l.color = 1;
  return l;
}

std::string signed_term(double v) { return (v < 0 ? " - " : " + ") + format("%.3g", std::abs(v)); }

std::string fit_label(const char* y, const calib::LinearFit& f, const char* x, bool window) {
  std::string s = std::string("fit ") + y + " = " + format("%.4g", f.slope) + " " + x + signed_term(f.intercept);
  if (window) s += " on [" + num(f.x_lo) + ", " + num(f.x_hi) + "]";
  return s;
}

}  // namespace

void StateCapture::operator()(const calib::DiaphragmCase& d, const fem::AxisymmetricSolid& solid, const fem::Vector& x,
                              const calib::SweepRow* row) {
  // Sweeps of different diaphragms call concurrently (calib::characterise): the snapshots and the VTU text
  // are made outside the lock, only the maps are shared. One diaphragm's calls come from one sweep, in order.
  const bool ramp = d.options.load_case == calib::LoadCase::pressure;
  if (!row && (!fields_ || ramp)) return;
  if (!row) {
    // A step between stations: its fields are written only for a failed run's diagnostics, so only the state
    // is kept here (materialize() makes its fields if the sweep fails, while its solid still exists).
    const double key = solid.shaft_displacement(x);
    std::lock_guard<std::mutex> lock(m_);
    pending_[d.name()].push_back({key, x});
    return;
  }
  // A station: the nodal stresses once, for the shape and the fields.
  const std::vector<fem::PointStress> ns = solid.nodal_stresses(x);
  {
    ShapeSnapshot shot = snapshot(solid, x, d.setup.rigid, row->x_mm, row->p_MPa, ns);
    std::lock_guard<std::mutex> lock(m_);
    shapes_[d.name()].push_back(std::move(shot));
  }
  if (!fields_) return;
  // Keyed by stroke (a ramp's by pressure).
  const double key = ramp ? row->p_MPa : solid.shaft_displacement(x);
  const std::string file = field_file(d.name(), key, ramp);
  {
    std::lock_guard<std::mutex> lock(m_);
    for (const auto& f : fields_of_[d.name()])
      if (f.file == file) return;
  }
  Field f = field(d, solid, x, key, file, &ns);
  std::lock_guard<std::mutex> lock(m_);
  fields_of_[d.name()].push_back(std::move(f));
}

std::string StateCapture::field_file(const std::string& name, double key, bool ramp) {
  return name + (ramp ? "_p" + format("%+09.6f", key) : "_x" + format("%+010.6f", key)) + ".vtu";
}

void StateCapture::materialize(const calib::DiaphragmCase& d, const fem::AxisymmetricSolid& solid) {
  if (!fields_) return;
  std::vector<Pending> todo;
  {
    std::lock_guard<std::mutex> lock(m_);
    todo.swap(pending_[d.name()]);
  }
  for (const Pending& p : todo) {
    const std::string file = field_file(d.name(), p.key, false);
    {
      std::lock_guard<std::mutex> lock(m_);
      bool have = false;
      for (const auto& f : fields_of_[d.name()]) have = have || f.file == file;
      if (have) continue;
    }
    Field f = field(d, solid, p.x, p.key, file);
    f.station = false;
    std::lock_guard<std::mutex> lock(m_);
    fields_of_[d.name()].push_back(std::move(f));
  }
}

void StateCapture::station(const calib::DiaphragmCase& d, int sweep, const fem::AxisymmetricSolid& solid,
                           const fem::Vector& x, const calib::SweepRow& row) {
  if (!fields_) return;
  const std::string file = d.name() + "_p" + num(row.p_MPa) + "MPa_x" + format("%+010.6f", row.x_mm) + ".vtu";
  Field f = field(d, solid, x, row.x_mm, file);
  std::lock_guard<std::mutex> lock(m_);
  auto& slot = others_[d.name()][sweep];
  slot.first = row.p_MPa;
  for (const auto& g : slot.second)
    if (g.file == file) return;
  slot.second.push_back(std::move(f));
}

StateCapture::Field StateCapture::field(const calib::DiaphragmCase& d, const fem::AxisymmetricSolid& solid,
                                        const fem::Vector& x, double key, std::string file,
                                        const std::vector<fem::PointStress>* nodal) {
  std::string vtu = nodal ? fem::solution_vtu(solid, x, *nodal) : fem::solution_vtu(solid, x);
  // The rigid parts as a dataset of their own (polylines in the (r, z) plane, the shaft's parts moved with
  // it), so that a picture in ParaView shows what the rubber rolls on.
  std::string rigid;
  if (!d.setup.rigid.empty()) {
    const double dz = solid.shaft_displacement(x);
    std::vector<std::vector<Eigen::Vector2d>> lines;
    std::vector<std::string> names;
    for (const auto& part : d.setup.rigid) {
      std::vector<Eigen::Vector2d> line;
      for (const auto& e : part.surface)
        for (const auto& q : mesh::polygonize(e, 0.01)) line.push_back({q.x(), q.y() + (part.moves_with_shaft ? dz : 0.0)});
      lines.push_back(std::move(line));
      names.push_back(part.name);
    }
    rigid = polylines_vtu(lines, names);
  }
  const std::string rigid_file = rigid.empty() ? "" : "rigid_" + file;
  return {key, std::move(file), std::move(vtu), rigid_file, std::move(rigid), true};
}

void StateCapture::forget(const std::string& diaphragm, int sweep) {
  std::lock_guard<std::mutex> lock(m_);
  auto it = others_.find(diaphragm);
  if (it != others_.end()) it->second.erase(sweep);
}

void StateCapture::forget(const std::string& diaphragm) {
  std::lock_guard<std::mutex> lock(m_);
  shapes_.erase(diaphragm);
  fields_of_.erase(diaphragm);
  pending_.erase(diaphragm);
}


std::vector<ShapeSnapshot> StateCapture::shapes(const std::string& diaphragm) const {
  std::lock_guard<std::mutex> lock(m_);
  auto it = shapes_.find(diaphragm);
  return it == shapes_.end() ? std::vector<ShapeSnapshot>{} : it->second;
}

void StateCapture::write_fields(const OutputFolder& out) const {
  std::vector<std::string> names;
  {
    std::lock_guard<std::mutex> lock(m_);
    for (const auto& kv : fields_of_) names.push_back(kv.first);
  }
  for (const auto& name : names) write_fields(out, name);
}

bool StateCapture::write_fields(const OutputFolder& out, const std::string& name, bool every_step) const {
  // The diaphragm's sweep is over, so its list is final; map nodes stay where they are while other
  // diaphragms add theirs, so it is read outside the lock.
  const std::vector<Field>* fields = nullptr;
  {
    std::lock_guard<std::mutex> lock(m_);
    auto it = fields_of_.find(name);
    if (it == fields_of_.end()) return false;
    fields = &it->second;
  }
  std::vector<const Field*> order;
  for (const auto& f : *fields)
    if (f.station || every_step) order.push_back(&f);
  std::sort(order.begin(), order.end(), [](const Field* a, const Field* b) { return a->key < b->key; });
  std::ostringstream pvd;
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
  for (const Field* f : order) {
    write_text_atomically(out.path("fields/" + f->file), f->vtu);
    pvd << "    <DataSet timestep=\"" << num(f->key) << "\" part=\"0\" file=\"fields/" << f->file << "\"/>\n";
    if (!f->rigid_file.empty()) {
      write_text_atomically(out.path("fields/" + f->rigid_file), f->rigid_vtu);
      pvd << "    <DataSet timestep=\"" << num(f->key) << "\" part=\"1\" file=\"fields/" << f->rigid_file << "\"/>\n";
    }
  }
  pvd << "  </Collection>\n</VTKFile>\n";
  write_text_atomically(out.path(name + ".pvd"), pvd.str());
  // The other pressures, one collection each.
  std::map<int, std::pair<double, std::vector<Field>>> others;
  {
    std::lock_guard<std::mutex> lock(m_);
    auto it = others_.find(name);
    if (it != others_.end()) others = it->second;
  }
  for (auto& [sweep, slot] : others) {
    auto& list = slot.second;
    std::sort(list.begin(), list.end(), [](const Field& a, const Field& b) { return a.key < b.key; });
    std::ostringstream p;
    p << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
    for (const Field& f : list) {
      write_text_atomically(out.path("fields/" + f.file), f.vtu);
      p << "    <DataSet timestep=\"" << num(f.key) << "\" part=\"0\" file=\"fields/" << f.file << "\"/>\n";
      if (!f.rigid_file.empty()) {
        write_text_atomically(out.path("fields/" + f.rigid_file), f.rigid_vtu);
        p << "    <DataSet timestep=\"" << num(f.key) << "\" part=\"1\" file=\"fields/" << f.rigid_file << "\"/>\n";
      }
    }
    p << "  </Collection>\n</VTKFile>\n";
    write_text_atomically(out.path(name + "_p" + num(slot.first) + "MPa.pvd"), p.str());
  }
  return true;
}

void write_curve_plots(const OutputFolder& out, const calib::DiaphragmResult& r) {
  const auto& c = r.coefficients;
  const auto& s = c.sweeps.front();
  const bool ramp = c.load_case == calib::LoadCase::pressure;
  std::vector<double> x, F, V, vm, vmx;
  for (const auto& row : s.rows)
    x.push_back(ramp ? row.p_MPa : row.x_mm), F.push_back(row.F_N), V.push_back(row.V_mm3),
        vm.push_back(row.max_von_mises_MPa), vmx.push_back(row.max_von_mises_excl_MPa);
  const std::string xlabel = ramp ? "liquid pressure p (MPa)" : "shaft displacement x (mm)";
  plot::Figure fig;
  fig.title =
      ramp ? c.name + ": shaft force, displaced volume and stress as the pressure ramps (shaft held at x = " +
                 num(s.rows.empty() ? 0.0 : s.rows.front().x_mm) + " mm)"
           : c.name + ": shaft force, displaced volume and stress over the stroke (p = " + num(s.pressure) + " MPa)";
  fig.columns = 1;
  // The curve breaks where the path jumped (a snap between two stations: the line would draw states that do
  // not exist), and the stations that are no design states are marked: past a crease's onset (metastable,
  // creased at the mesh's scale) and unstable equilibria.
  auto curve = [&](const std::vector<double>& y, const std::string& label, int colour, std::vector<plot::Series>& out) {
    std::size_t start = 0;
    for (std::size_t i = 1; i <= s.rows.size(); ++i)
      if (i == s.rows.size() || s.rows[i].snaps_passed != s.rows[i - 1].snaps_passed) {
        plot::Series seg{start == 0 ? label : "", {}, {}, plot::Style::line_markers, colour};
        for (std::size_t k = start; k < i; ++k) seg.x.push_back(x[k]), seg.y.push_back(y[k]);
        out.push_back(std::move(seg));
        start = i;
      }
    plot::Series past{"past a crease's onset (metastable)", {}, {}, plot::Style::markers, 3};
    past.marker = plot::Marker::cross, past.marker_size = 1.8;
    plot::Series unstable{"unstable equilibrium", {}, {}, plot::Style::markers, 4};
    unstable.marker = plot::Marker::diamond, unstable.marker_size = 1.8;
    for (std::size_t k = 0; k < s.rows.size(); ++k) {
      if (calib::beyond_crease_onset(s, s.rows[k])) past.x.push_back(x[k]), past.y.push_back(y[k]);
      if (s.rows[k].unstable_modes > 0) unstable.x.push_back(x[k]), unstable.y.push_back(y[k]);
    }
    if (!past.x.empty()) out.push_back(std::move(past));
    if (!unstable.x.empty()) out.push_back(std::move(unstable));
  };
  plot::Panel pf;
  pf.x.label = xlabel;
  pf.y.label = "shaft force F (N)";
  curve(F, "FE", 0, pf.series);
  pf.series.push_back(ramp ? fit_series(c.ramp_force_fit, fit_label("F", c.ramp_force_fit, "p", false))
                           : fit_series(c.force_fit, fit_label("F", c.force_fit, "x", true)));
  pf.legend = plot::LegendPosition::bottom_right;  // force and volume rise with x: that corner is empty
  plot::Panel pv;
  pv.x.label = xlabel;
  pv.y.label = "displaced volume V (mm3)";
  curve(V, "FE", 0, pv.series);
  pv.series.push_back(ramp ? fit_series(c.ramp_volume_fit, fit_label("V", c.ramp_volume_fit, "p", false))
                           : fit_series(c.volume_fit, fit_label("V", c.volume_fit, "x", false)));
  pv.legend = plot::LegendPosition::bottom_right;
  plot::Panel ps;
  ps.x.label = xlabel;
  ps.y.label = "max von Mises stress (MPa)";
  ps.series.push_back({"maximum (incl. singular corners)", x, vm, plot::Style::line_markers, 2});
  curve(vmx, "outside exclusion radius", 0, ps.series);
  if (c.stress.allowable_MPa > 0) {
    plot::Series a;
    a.label = "allowable " + format("%.3g", c.stress.allowable_MPa) + " MPa";
    a.x = {x.front(), x.back()};
    a.y = {c.stress.allowable_MPa, c.stress.allowable_MPa};
    a.dash = plot::Dash::dashed;
    a.color = 3;
    ps.series.push_back(a);
  }
  // Room above the data for the legend: the stress rises with the stroke, the upper half stays empty.
  double top = c.stress.allowable_MPa;
  for (double v : vm) top = std::max(top, v);
  ps.y.range = std::make_pair(0.0, 2.4 * top);
  ps.legend = plot::LegendPosition::top_left;
  fig.panels = {pf, pv, ps};
  fig.height_px = 1000;
  plot::write_png(fig, out.path(c.name + "_curves.png"));
  plot::write_svg(fig, out.path(c.name + "_curves.svg"));
}

std::vector<ShapeStation> shape_stations(std::vector<ShapeSnapshot> all, calib::LoadCase load_case,
                                         const calib::DiaphragmCoefficients* co) {
  std::vector<ShapeStation> out;
  if (all.empty()) return out;
  const bool ramp = load_case == calib::LoadCase::pressure;
  auto key = [&](const ShapeSnapshot& s) { return ramp ? s.p_MPa : s.x_mm; };
  std::sort(all.begin(), all.end(), [&](const auto& a, const auto& b) {
    return key(a) != key(b) ? key(a) < key(b) : a.p_MPa < b.p_MPa;
  });
  // The stations that matter, each with why: the stroke's ends and the mounted state, the fit window's ends,
  // the largest stress, a crease's onset, a snap (stroke); start, a third, two thirds, end (ramp).
  std::vector<const ShapeSnapshot*> pick;
  std::vector<std::string> why;
  const double p_ref = co && !co->sweeps.empty() ? co->sweeps.front().pressure : all.front().p_MPa;
  auto nearest = [&](double v, double p, const std::string& reason) {
    auto find = [&](double pp) {
      const ShapeSnapshot* best = nullptr;
      for (const auto& s : all)
        if (ramp || std::abs(s.p_MPa - pp) < 1e-12)
          if (!best || std::abs(key(s) - v) < std::abs(key(*best) - v)) best = &s;
      return best;
    };
    const ShapeSnapshot* best = find(p);
    std::string reason_here = reason;
    if (!best) {
      // Only the reference pressure's shapes are kept: the same stroke there, saying where it happened.
      best = find(p_ref);
      if (!best) return;
      if (!reason.empty()) reason_here += " (" + format("%.3g", p) + " MPa)";
    }
    const auto it = std::find(pick.begin(), pick.end(), best);
    if (it == pick.end()) {
      pick.push_back(best);
      why.push_back(reason_here);
    } else if (!reason_here.empty()) {
      std::string& w = why[static_cast<std::size_t>(it - pick.begin())];
      w += (w.empty() ? "" : ", ") + reason_here;
    }
  };
  std::vector<double> refs;
  for (const auto& s : all)
    if (std::abs(s.p_MPa - p_ref) < 1e-12) refs.push_back(key(s));
  const double lo = refs.empty() ? key(all.front()) : refs.front(), hi = refs.empty() ? key(all.back()) : refs.back();
  if (ramp) {
    for (double f : {0.0, 1.0 / 3, 2.0 / 3, 1.0}) nearest(lo + f * (hi - lo), 0, "");
  } else {
    nearest(lo, p_ref, "end"), nearest(hi, p_ref, "end"), nearest(0.0, p_ref, "mounted");
    if (co) {
      const auto& st = co->stress;
      nearest(co->force_fit.x_lo, p_ref, "fit"), nearest(co->force_fit.x_hi, p_ref, "fit");
      if (st.max_MPa > 0) nearest(st.max_x_mm, st.max_p_MPa, "max stress");
      if (st.crease && !st.crease->ramp) nearest(st.crease->onset, st.crease->p_MPa, "crease");
      for (const auto& sw : co->sweeps)
        if (!sw.snaps.empty()) {
          nearest(sw.snaps.front().x_mm, sw.pressure, "snap");
          break;
        }
    }
  }
  std::vector<std::size_t> order(pick.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return key(*pick[a]) != key(*pick[b]) ? key(*pick[a]) < key(*pick[b]) : pick[a]->p_MPa < pick[b]->p_MPa;
  });
  for (std::size_t i : order) out.push_back({*pick[i], why[i]});
  return out;
}

std::string write_shape_plots(const OutputFolder& out, const std::string& name, std::vector<ShapeSnapshot> all,
                              calib::LoadCase load_case, const calib::DiaphragmCoefficients* co) {
  const std::vector<ShapeStation> stations = shape_stations(std::move(all), load_case, co);
  if (stations.empty()) return {};
  const bool ramp = load_case == calib::LoadCase::pressure;
  const double p_ref = co && !co->sweeps.empty() ? co->sweeps.front().pressure : stations.front().shape.p_MPa;
  std::vector<const ShapeSnapshot*> pick;
  std::vector<std::string> why;
  for (const auto& st : stations) pick.push_back(&st.shape), why.push_back(st.why);
  double vmax = 0;
  for (const auto* s : pick)
    for (double v : s->von_mises) vmax = std::max(vmax, v);
  // A common window: the rubber's extent over the picked stations, with a margin.
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto* s : pick)
    for (const auto& t : s->triangles)
      for (int k = 0; k < 3; ++k)
        x0 = std::min(x0, t[2 * k]), x1 = std::max(x1, t[2 * k]), y0 = std::min(y0, t[2 * k + 1]),
        y1 = std::max(y1, t[2 * k + 1]);
  const double m = 0.08 * std::max(x1 - x0, y1 - y0);
  plot::Figure fig;
  fig.title =
      name + ": deformed shape, von Mises stress (MPa), " + (ramp ? "at liquid pressures p" : "at shaft strokes x");
  fig.columns = 2;
  for (std::size_t i = 0; i < pick.size(); ++i) {
    const ShapeSnapshot* s = pick[i];
    plot::Panel p;
    p.title = ramp ? "p = " + format("%.3g", s->p_MPa) + " MPa" : "x = " + format("%.3g", s->x_mm) + " mm";
    if (!ramp && std::abs(s->p_MPa - p_ref) > 1e-12) p.title += ", p = " + format("%.3g", s->p_MPa) + " MPa";
    if (!why[i].empty()) p.title += ": " + why[i];
    p.x.label = "r (mm)";
    p.y.label = "z (mm)";
    p.x.range = std::make_pair(std::max(0.0, x0 - m), x1 + m);
    p.y.range = std::make_pair(y0 - m, y1 + m);
    p.grid = false;
    p.equal_aspect = true;
    p.legend = plot::LegendPosition::none;
    p.field = plot::FieldLayer{s->triangles, s->von_mises, std::make_pair(0.0, vmax > 0 ? vmax : 1.0),
                               "von Mises (MPa)", s->nodes};
    for (const auto& line : s->rigid) {
      plot::Series r;
      for (const auto& [a, b] : line) r.x.push_back(a), r.y.push_back(b);
      r.color = 6;  // black
      r.width = 1.0;
      p.series.push_back(std::move(r));
    }
    fig.panels.push_back(std::move(p));
  }
  // Rows as tall as the cross-section needs at the panels' width (about 325 px of plot in each of two
  // columns, 110 px of titles and labels): a flat CD needs about half a tall RD's height.
  const double r0 = std::max(0.0, x0 - m), aspect = (y1 - y0 + 2 * m) / std::max(1e-9, x1 + m - r0);
  const int row_px = static_cast<int>(std::clamp(325 * aspect + 140, 250.0, 460.0));
  fig.height_px = row_px * static_cast<int>((fig.panels.size() + 1) / 2) + 60;
  fig.width_px = 1100;
  plot::write_png(fig, out.path(name + "_shapes.png"));
  plot::write_svg(fig, out.path(name + "_shapes.svg"));
  std::string caption = ramp ? "Shapes at p =" : "Shapes at x =";
  for (std::size_t i = 0; i < pick.size(); ++i)
    caption += std::string(i ? "," : "") + " " + format("%.3g", ramp ? pick[i]->p_MPa : pick[i]->x_mm) +
               (why[i].empty() ? "" : " (" + why[i] + ")");
  return caption + (ramp ? " MPa." : " mm.");
}

}  // namespace diaphragm::app
