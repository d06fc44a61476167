from moorsweep.cli import app

app()
