#pragma once
// talus: a header-only, policy-based discrete element method toolkit.
#include "talus/boundary.hpp"
#include "talus/check.hpp"
#include "talus/contact.hpp"
#include "talus/core.hpp"
#include "talus/force.hpp"
#include "talus/insert.hpp"
#include "talus/integrate.hpp"
#include "talus/neighbor.hpp"
#include "talus/observe.hpp"
#include "talus/pipeline.hpp"
