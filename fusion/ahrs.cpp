#include "fusion/tool_attitude.hpp"
