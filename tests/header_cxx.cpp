// Compiles the public header as C++ (with -Wall -Wextra -pedantic -Werror):
// the API must be usable from C++ callers.
#include "wavecast.h"

int main()
{
    wcast_error err;
    wcast_error_init(&err);
    wcast_volume *volume = nullptr;
    wcast_volume_destroy(volume);
    return wcast_version_number() == WCAST_VERSION_NUMBER ? 0 : 1;
}
