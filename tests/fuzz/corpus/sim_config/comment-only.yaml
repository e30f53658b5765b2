# nothing here
---
