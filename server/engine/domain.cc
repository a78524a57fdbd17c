#include "server/engine/domain.h"
// stub: replaced by the domain work
