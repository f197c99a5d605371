/* cli: the tools may include any layer, and a commented-out include counts for nothing: */
/* #include "missing.h" */
#include "r.h"
