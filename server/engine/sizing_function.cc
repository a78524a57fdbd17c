#include "server/engine/sizing_function.h"
// stub: replaced by the sizing work
