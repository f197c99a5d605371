/* f: includes a header that is nowhere. */
#include "nothere.h"
