/* Must not link (cross/cross.mk heap_guard.ok): the firmware link refuses any heap. */
#include <stdlib.h>

int main(void) {
    void *volatile p = malloc(16);
    return p != 0;
}
