from cgscale.cli import main

main()
