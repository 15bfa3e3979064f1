// failtest-expect: this stage did not declare the field it asks for
// failtest-max-errors: 1
// A stage sees only the fields it declared, even when the store holds more.
#include "talus/talus.hpp"

using namespace talus;

using scene = simulation<dim<3>, double, hertz, brute_force, velocity_verlet, no_boundaries>;
using drift_access = field_access<reads<field::velocity>, writes<field::position>>;

int main() {
    scene::store_type store;
    store.push_back_zero();
    [[maybe_unused]] const auto view = view_of<drift_access>(store);
#ifdef TALUS_FAILTEST
    const auto mass = view.get<field::mass>();
#else
    const auto mass = store.get<field::mass>();
#endif
    return mass.size() == 1 ? 0 : 1;
}
