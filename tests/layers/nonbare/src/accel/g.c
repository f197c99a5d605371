/* g: names a folder in its include. */
#include "scene/s.h"
