#include "server/engine/packing_verifier.h"
// stub: replaced by the verifier work
