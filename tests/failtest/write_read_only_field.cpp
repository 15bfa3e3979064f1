// failtest-expect: no match for .operator=.
// failtest-expect: aka .const Eigen::Matrix<double, 3, 1>.
// A stage that declares it reads velocity cannot write it: its view hands out a span of const.
#include "talus/talus.hpp"

using namespace talus;

using scene = simulation<dim<3>, double, hertz, brute_force, velocity_verlet, no_boundaries>;
using drift_access = field_access<reads<field::velocity>, writes<field::position>>;

int main() {
    scene::store_type store;
    store.push_back_zero();
    const auto view = view_of<drift_access>(store);
#ifdef TALUS_FAILTEST
    view.get<field::velocity>()[0] = vec<double, 3>::Zero();
#else
    view.get<field::position>()[0] += 1e-3 * view.get<field::velocity>()[0];
#endif
    return view.size() == 1 ? 0 : 1;
}
