from tart.cli import main

raise SystemExit(main())
