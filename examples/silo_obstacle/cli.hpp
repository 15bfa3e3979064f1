#pragma once
// Command-line parsing with units: "--outlet 12.5mm", "--duration=3s". A value without a unit, with
// the wrong kind of unit, or out of range is an error that names the option.
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "silo.hpp"

namespace silo {

class usage_error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct options {
    config scene;
    std::string output = "silo.h5";
    bool quiet = false;
    bool help = false;
};

inline const char* usage_text() {
    return R"(usage: silo_obstacle [options]
  --dim 2|3                  2D discs or quasi-2D spheres between walls (default 2)
  --outlet LENGTH            outlet width D (default 12.5mm)
  --obstacle-diameter LENGTH cylinder diameter D_obs; 0 = no obstacle (default 0)
  --obstacle-gap LENGTH      h_o, outlet plane to the obstacle's lowest point
  --width LENGTH             silo width L (default 100mm)
  --depth LENGTH             silo depth W (default 1.5mm)
  --fill-height LENGTH       settled fill height (default 150mm)
  --diameter LENGTH          mean particle diameter (default 1.1mm)
  --diameter-spread LENGTH   uniform spread +- (default 0.1mm)
  --duration TIME            discharge time after opening (default 1s)
  --settle-max TIME          longest settling time (default 1.5s)
  --steady-from TIME         steady Q fitted from this time to the end (default 0.2s)
  --flow-window TIME         window of Q(t) (default 0.1s)
  --profile-times T,T,...    times of the v_z(x) profiles at z = 5mm (default 0.5s)
  --profile-window TIME      averaging window around each profile time (default 0.1s)
  --snapshot-times T,T,...   particle snapshots (0 = at opening)
  --dt-fraction X            time step as a fraction of the Rayleigh time (default 0.25)
  --skin LENGTH              Verlet skin (default 0.4mm)
  --recycle                  put discharged particles back on top (constant head)
  --seed N                   random seed (default 1)
  --threads N                threads (default: OMP_NUM_THREADS, else all cores); results do not depend on it
  --output FILE.h5           HDF5 output; an .xmf for ParaView is written beside it
  --quiet                    no progress bar
Lengths take m, cm, mm or um; times s, ms or us (e.g. 12.5mm, 3s).)";
}

namespace detail {

inline double parse_number(const std::string& option, const std::string& text, std::size_t& used) {
    try {
        return std::stod(text, &used);
    } catch (const std::exception&) {
        throw usage_error(option + ": '" + text + "' is not a number");
    }
}

inline double parse_scaled(const std::string& option, const std::string& text, const std::map<std::string, double>& units,
                           const std::string& kind, const std::string& example) {
    std::size_t used = 0;
    const double v = parse_number(option, text, used);
    const std::string unit = text.substr(used);
    if (unit.empty()) throw usage_error(option + ": '" + text + "' has no unit; expected a " + kind + " such as " + example);
    const auto it = units.find(unit);
    if (it == units.end()) {
        std::string allowed;
        for (const auto& [u, s] : units) allowed += (allowed.empty() ? "" : ", ") + u;
        throw usage_error(option + ": '" + unit + "' is not a unit of " + kind + "; use one of " + allowed);
    }
    return v * it->second;
}

} // namespace detail

inline units::length parse_length(const std::string& option, const std::string& text) {
    static const std::map<std::string, double> u{{"m", 1.0}, {"cm", 1e-2}, {"mm", 1e-3}, {"um", 1e-6}};
    return units::length::from_value(detail::parse_scaled(option, text, u, "length", "12.5mm"));
}

inline units::time parse_time(const std::string& option, const std::string& text) {
    static const std::map<std::string, double> u{{"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}};
    return units::time::from_value(detail::parse_scaled(option, text, u, "time", "3s"));
}

inline std::vector<units::time> parse_times(const std::string& option, const std::string& text) {
    std::vector<units::time> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t comma = text.find(',', start);
        const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (item.empty()) throw usage_error(option + ": empty item in '" + text + "'");
        out.push_back(parse_time(option, item));
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

inline double parse_plain(const std::string& option, const std::string& text) {
    std::size_t used = 0;
    const double v = detail::parse_number(option, text, used);
    if (used != text.size()) throw usage_error(option + ": '" + text + "' is not a plain number");
    return v;
}

inline options parse(int argc, char** argv) {
    options o;
    std::vector<std::string> args(argv + 1, argv + argc);
    for (std::size_t k = 0; k < args.size(); ++k) {
        std::string name = args[k], value;
        const bool has_eq = name.rfind("--", 0) == 0 && name.find('=') != std::string::npos;
        if (has_eq) {
            value = name.substr(name.find('=') + 1);
            name = name.substr(0, name.find('='));
        }
        auto next = [&]() -> std::string {
            if (has_eq) return value;
            if (k + 1 >= args.size()) throw usage_error(name + ": missing value");
            return args[++k];
        };
        config& c = o.scene;
        if (name == "--help" || name == "-h") o.help = true;
        else if (name == "--quiet") o.quiet = true;
        else if (name == "--recycle") c.recycle = true;
        else if (name == "--dim") {
            const double v = parse_plain(name, next());
            if (v != 2 && v != 3) throw usage_error("--dim: " + talus::detail::to_text(v) + " is out of range: expected 2 or 3");
            c.dim = static_cast<int>(v);
        } else if (name == "--threads") {
            const std::string text = next();
            const double v = parse_plain(name, text);
            if (!(v >= 1 && v <= 1024 && v == std::floor(v)))
                throw usage_error("--threads: '" + text + "' is out of range: expected a whole number from 1 to 1024");
            c.threads = static_cast<int>(v);
        } else if (name == "--outlet") c.outlet = parse_length(name, next());
        else if (name == "--obstacle-diameter") c.obstacle_diameter = parse_length(name, next());
        else if (name == "--obstacle-gap") c.obstacle_gap = parse_length(name, next());
        else if (name == "--width") c.width = parse_length(name, next());
        else if (name == "--depth") c.depth = parse_length(name, next());
        else if (name == "--fill-height") c.fill_height = parse_length(name, next());
        else if (name == "--diameter") c.diameter = parse_length(name, next());
        else if (name == "--diameter-spread") c.diameter_spread = parse_length(name, next());
        else if (name == "--skin") c.skin = parse_length(name, next());
        else if (name == "--duration") c.duration = parse_time(name, next());
        else if (name == "--settle-max") c.settle_max = parse_time(name, next());
        else if (name == "--steady-from") c.steady_from = parse_time(name, next());
        else if (name == "--flow-window") c.flow_window = parse_time(name, next());
        else if (name == "--profile-window") c.profile_window = parse_time(name, next());
        else if (name == "--profile-times") c.profile_times = parse_times(name, next());
        else if (name == "--snapshot-times") c.snapshot_times = parse_times(name, next());
        else if (name == "--dt-fraction") c.time_step_fraction = parse_plain(name, next());
        else if (name == "--seed") {
            const double v = parse_plain(name, next());
            if (v < 0 || v != std::floor(v)) throw usage_error("--seed: expected a whole number >= 0");
            c.seed = static_cast<std::uint64_t>(v);
        } else if (name == "--output") {
            o.output = next();
            if (o.output.size() < 4 || o.output.substr(o.output.size() - 3) != ".h5")
                throw usage_error("--output: '" + o.output + "' must end in .h5");
        } else throw usage_error("unknown option '" + name + "' (see --help)");
    }
    if (!o.help) o.scene.validate();
    return o;
}

} // namespace silo
